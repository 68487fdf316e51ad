//! The URDF's visual geometry in the recording: boxes, cylinders, capsules and spheres as Rerun
//! primitives, and meshes (STL, OBJ, glTF) where their files exist, each under its link's entity
//! (`P/robot/links/LINK/visual/I`), static. The RH5v2 meshes are not shipped, so for RH5 this
//! writes nothing and the capsules of `P/robot/skeleton` draw the robot.

use super::robot::f32x3;
use super::PlanContext;
use crate::ocp::LiftProblem;
use crate::spatial::Se3;
use nalgebra::{Rotation3, UnitQuaternion};
use rerun::{
    Asset3D, Boxes3D, Capsules3D, Cylinders3D, Ellipsoids3D, Quaternion, RecordingStream,
    Transform3D,
};
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A visual shape in its link frame.
#[derive(Clone, Debug)]
enum Shape {
    /// Full sizes (m).
    Box([f64; 3]),
    /// Radius and length (m), along z, centred.
    Cylinder(f64, f64),
    /// Radius and length of the cylindrical part (m), along z, centred.
    Capsule(f64, f64),
    /// Radius (m).
    Sphere(f64),
    /// An existing mesh file and its scale.
    Mesh(PathBuf, [f64; 3]),
}

/// The visuals of every link, read from the problem's URDF.
pub(crate) struct Visuals {
    links: Vec<(String, Vec<(Se3, Shape)>)>,
}

/// The mesh file a URDF names, relative to the URDF's directory (a `package://` or `file://`
/// prefix is dropped), if it exists and Rerun can load its format.
fn mesh_file(urdf_dir: &Path, filename: &str) -> Option<PathBuf> {
    let name = filename
        .strip_prefix("package://")
        .or_else(|| filename.strip_prefix("file://"))
        .unwrap_or(filename);
    let path = urdf_dir.join(name);
    let ext = path.extension()?.to_str()?.to_lowercase();
    (matches!(ext.as_str(), "stl" | "obj" | "glb" | "gltf") && path.is_file()).then_some(path)
}

impl Visuals {
    /// Reads the visuals of `problem`'s URDF; a URDF that cannot be read again gives none (the
    /// model was built from it, so this does not happen in practice).
    pub(crate) fn from_problem(problem: &LiftProblem) -> Self {
        let urdf = Path::new(&problem.source().urdf);
        let dir = urdf.parent().unwrap_or(Path::new("."));
        let Ok(robot) = urdf_rs::read_file(urdf) else { return Visuals { links: vec![] } };
        let links = robot
            .links
            .iter()
            .map(|l| {
                let shapes = l
                    .visual
                    .iter()
                    .filter_map(|v| {
                        let origin = Se3::from_xyz_rpy(v.origin.xyz.0, v.origin.rpy.0);
                        let shape = match &v.geometry {
                            urdf_rs::Geometry::Box { size } => Shape::Box(size.0),
                            urdf_rs::Geometry::Cylinder { radius, length } => {
                                Shape::Cylinder(*radius, *length)
                            }
                            urdf_rs::Geometry::Capsule { radius, length } => {
                                Shape::Capsule(*radius, *length)
                            }
                            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere(*radius),
                            urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh(
                                mesh_file(dir, filename)?,
                                scale.map_or([1.0; 3], |s| s.0),
                            ),
                        };
                        Some((origin, shape))
                    })
                    .collect();
                (l.name.clone(), shapes)
            })
            .filter(|(_, s): &(String, Vec<_>)| !s.is_empty())
            .collect();
        Visuals { links }
    }

    /// Logs every visual under its link, static.
    pub(crate) fn write(&self, rec: &RecordingStream, ctx: &PlanContext) -> Result<()> {
        let f32 = |x: f64| x as f32;
        for (link, shapes) in &self.links {
            for (i, (origin, shape)) in shapes.iter().enumerate() {
                let path = ctx.path(&["robot", "links", link, "visual", &i.to_string()]);
                let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    origin.rotation,
                ))
                .coords;
                let mut placement = Transform3D::from_translation_rotation(
                    f32x3(&origin.translation),
                    Quaternion::from_xyzw([f32(q.x), f32(q.y), f32(q.z), f32(q.w)]),
                );
                match shape {
                    Shape::Box(s) => rec.log_static(
                        path.clone(),
                        &Boxes3D::from_sizes([[f32(s[0]), f32(s[1]), f32(s[2])]]),
                    )?,
                    Shape::Cylinder(r, l) => rec.log_static(
                        path.clone(),
                        &Cylinders3D::from_lengths_and_radii([f32(*l)], [f32(*r)]),
                    )?,
                    Shape::Capsule(r, l) => rec.log_static(
                        path.clone(),
                        &Capsules3D::from_lengths_and_radii([f32(*l)], [f32(*r)])
                            .with_translations([[0.0, 0.0, -f32(*l) / 2.0]]),
                    )?,
                    Shape::Sphere(r) => {
                        rec.log_static(path.clone(), &Ellipsoids3D::from_radii([f32(*r)]))?
                    }
                    Shape::Mesh(file, scale) => {
                        placement =
                            placement.with_scale([f32(scale[0]), f32(scale[1]), f32(scale[2])]);
                        rec.log_static(path.clone(), &Asset3D::from_file_path(file)?)?
                    }
                }
                rec.log_static(path, &placement)?;
            }
        }
        Ok(())
    }
}
