//! `sqp-solve mpc PROBLEM.toml`: the offline plan, then the receding-horizon controller in
//! closed loop against the plant simulator, and the plan played open loop on the same plant.

use super::args::SolveArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use hybrid_trajopt::io::mpc_report::{write_mpc_outputs, MpcReport, PlantDescription};
use hybrid_trajopt::io::output::{default_dir, OutputDir};
use hybrid_trajopt::io::problem_file::VariantKind;
use hybrid_trajopt::mpc::{run_closed_loop, run_open_loop, Mpc, Reference};
use hybrid_trajopt::ocp::static_efforts;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, Trajectory};
use hybrid_trajopt::sim::{payload_scaled_model, Plant, PlantSettings, Push};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::process::ExitCode;

/// `mpc`'s arguments.
#[derive(Args)]
pub struct MpcCommand {
    #[command(flatten)]
    args: SolveArgs,
    /// How the plant differs from the controller's model, `KEY=VALUE,...`: `payload=+20%`
    /// (payload masses), `delay=1` (actuator delay in ticks), `noise=0.5%` (Gaussian effort
    /// noise per actuator and integration step, relative to the plan's largest |effort| of that
    /// actuator).
    #[arg(long, value_delimiter = ',')]
    mismatch: Vec<String>,
    /// A force pulse `FRAME:N:T0:DT`: N newtons downward (world −z), or a vector `FX;FY;FZ`,
    /// at the origin of FRAME from T0 for DT seconds (repeatable).
    #[arg(long)]
    push: Vec<String>,
    /// Length of the runs (s); default the plan's duration plus `[mpc] hold`.
    #[arg(long)]
    duration: Option<f64>,
    /// Receding-horizon intervals instead of `[mpc] horizon`.
    #[arg(long)]
    horizon: Option<usize>,
    /// The actuator delay (ticks) the controller compensates, instead of `[mpc] delay`
    /// (`--mismatch delay=D` is the plant's).
    #[arg(long)]
    delay: Option<usize>,
    /// Seed of the effort noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (default `out/<problem>-mpc`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The plant's mismatch from `--mismatch`.
struct Mismatch {
    payload: f64,
    delay: usize,
    noise: f64,
}

/// `+20%` → 0.2 (a relative change).
fn percent(key: &str, value: &str) -> Result<f64> {
    let Some(number) = value.trim().strip_suffix('%') else {
        bail!("--mismatch {key}={value}: give a percentage, e.g. {key}=+20%");
    };
    let p: f64 = number
        .trim_start_matches('+')
        .parse()
        .with_context(|| format!("--mismatch {key}={value}: not a number"))?;
    if !p.is_finite() {
        bail!("--mismatch {key}={value}: not finite");
    }
    Ok(p / 100.0)
}

fn parse_mismatch(items: &[String]) -> Result<Mismatch> {
    let mut m = Mismatch { payload: 1.0, delay: 0, noise: 0.0 };
    for item in items {
        let Some((key, value)) = item.split_once('=') else {
            bail!("--mismatch expects KEY=VALUE (payload, delay, noise), got `{item}`");
        };
        match key.trim() {
            "payload" => m.payload = 1.0 + percent("payload", value)?,
            "noise" => m.noise = percent("noise", value)?,
            "delay" => {
                m.delay = value
                    .trim()
                    .parse()
                    .with_context(|| format!("--mismatch delay={value}: a whole number of ticks"))?
            }
            other => bail!("--mismatch: unknown key `{other}` (payload, delay, noise)"),
        }
    }
    if m.payload <= 0.0 {
        bail!("--mismatch payload: the plant's payload must stay positive");
    }
    if m.noise < 0.0 {
        bail!("--mismatch noise: must be >= 0");
    }
    Ok(m)
}

fn parse_push(spec: &str, problem: &LiftProblem) -> Result<Push> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [frame, force, t0, dt] = parts[..] else {
        bail!("--push expects FRAME:N:T0:DT, got `{spec}`");
    };
    let frame_index = problem.model().frame_index(frame)?;
    let number = |s: &str, what: &str| -> Result<f64> {
        let x: f64 =
            s.trim().parse().with_context(|| format!("--push {spec}: bad {what} `{s}`"))?;
        if !x.is_finite() {
            bail!("--push {spec}: {what} is not finite");
        }
        Ok(x)
    };
    let force = if force.contains(';') {
        let c: Vec<f64> = force.split(';').map(|s| number(s, "force")).collect::<Result<_>>()?;
        let [x, y, z] = c[..] else { bail!("--push {spec}: a force vector has 3 entries") };
        Vector3::new(x, y, z)
    } else {
        Vector3::new(0.0, 0.0, -number(force, "force")?)
    };
    let (start, duration) = (number(t0, "start")?, number(dt, "duration")?);
    if duration < 0.0 {
        bail!("--push {spec}: negative duration");
    }
    Ok(Push { frame: frame_index, force, start, duration })
}

impl MpcCommand {
    /// Solves the plan, runs the closed loop and the open loop, writes and prints the results.
    pub fn run(self) -> Result<ExitCode> {
        let (file, problem) = self.args.load()?;
        if problem.variant() != VariantKind::Full {
            bail!("sqp-solve mpc runs on the full closed-loop model (variant `full`)");
        }
        let mut settings = file.mpc_settings()?;
        if let Some(n) = self.horizon {
            settings.horizon = n;
        }
        if let Some(d) = self.delay {
            settings.delay = d;
        }
        settings.validate()?;
        let mismatch = parse_mismatch(&self.mismatch)?;
        let pushes: Vec<Push> =
            self.push.iter().map(|p| parse_push(p, &problem)).collect::<Result<_>>()?;
        let dir = self.out.clone().unwrap_or_else(|| default_dir(problem.name(), "mpc"));
        let out = OutputDir::prepare(&dir)?;

        let options = self.args.solve_options(&problem)?;
        let plan = solve_problem(problem.clone(), options)?;
        if !plan.success() {
            bail!("the offline plan did not converge ({}): no plan to track", plan.summary.status);
        }
        let plan_info = serde_json::json!({
            "status": plan.summary.status, "iterations": plan.summary.iterations,
            "wall_time_s": plan.summary.wall_time_s,
        });
        eprintln!(
            "plan: {} after {} iterations, {:.2} s",
            plan.summary.status, plan.summary.iterations, plan.summary.wall_time_s
        );
        let duration = self
            .duration
            .unwrap_or(plan.trajectory.t.last().copied().unwrap_or(0.0) + settings.hold);
        if !(duration.is_finite() && duration > 0.0) {
            bail!("--duration must be positive");
        }
        let ticks = (duration * settings.rate).round().max(1.0) as usize;
        let plant_settings = PlantSettings {
            actuator_delay: mismatch.delay,
            noise_seed: self.seed,
            ..PlantSettings::default()
        };
        let make_plant = || -> Result<Plant> {
            let model = payload_scaled_model(problem.model(), mismatch.payload)?;
            let (u0, _) = static_efforts(&problem)?;
            let mut p = Plant::new(model, problem.q0(), problem.v0(), &u0, plant_settings.clone())?;
            for push in &pushes {
                p.add_push(push.clone())?;
            }
            p.set_effort_noise(&noise_levels(&plan.trajectory, mismatch.noise))?;
            Ok(p)
        };
        eprintln!(
            "mpc: N = {}, {} Hz, {} ticks, budget {} interior-point iterations per tick",
            settings.horizon, settings.rate, ticks, settings.qp_iterations
        );
        let mut mpc = Mpc::new(&problem, &plan.trajectory, settings.clone())?;
        let closed = run_closed_loop(&mut mpc, &mut make_plant()?, &problem, ticks)?;
        let reference = Reference::new(&problem, &plan.trajectory)?;
        let open = run_open_loop(&reference, &mut make_plant()?, &problem, ticks, settings.tick())?;
        let description = PlantDescription {
            payload_factor: mismatch.payload,
            actuator_delay: mismatch.delay,
            effort_noise: mismatch.noise,
            pushes: pushes
                .iter()
                .map(|p| {
                    let name = problem.model().frames()[p.frame].name.clone();
                    (name, [p.force.x, p.force.y, p.force.z], p.start, p.duration)
                })
                .collect(),
            dt: plant_settings.dt,
        };
        let report = MpcReport::new(&problem, &settings, description, plan_info, (&closed, &open));
        write_mpc_outputs(out.staging(), &problem, &plan.trajectory, &report, (&closed, &open))?;
        let dir = out.commit()?;
        print_report(&report);
        eprintln!(
            "  wrote {}/{{summary.json, closed_loop.json, open_loop.json, plan.json, *.svg}}",
            dir.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}

/// Per-actuator noise deviations: `fraction` of the plan's largest |effort|.
fn noise_levels(plan: &Trajectory, fraction: f64) -> Vec<f64> {
    let na = plan.actuator_names.len();
    (0..na).map(|a| fraction * plan.u.iter().map(|r| r[a].abs()).fold(0.0, f64::max)).collect()
}

fn print_report(r: &MpcReport) {
    let (m, o) = (&r.mpc, &r.open_loop);
    for ((name, c), (_, e)) in m.final_target_error.iter().zip(&o.final_target_error) {
        eprintln!(
            "  {name}: final distance to the target {:.3} mm closed loop, {:.1} mm open loop ({:.0}x)",
            c * 1e3,
            e * 1e3,
            e / c.max(f64::MIN_POSITIVE)
        );
    }
    eprintln!(
        "  distance to the plan: max {:.2} mm, mean {:.3} mm (open loop: max {:.1} mm)",
        m.max_reference_error * 1e3,
        m.mean_reference_error * 1e3,
        o.max_reference_error * 1e3
    );
    let t = &m.solve_time;
    eprintln!(
        "  time per tick: median {:.2} ms, p99 {:.2} ms, max {:.2} ms (first tick {:.0} ms); interior-point iterations per tick: median {:.0}, max {:.0}",
        t.median * 1e3,
        t.p99 * 1e3,
        t.max * 1e3,
        m.first_tick_time * 1e3,
        m.qp_iterations.median,
        m.qp_iterations.max
    );
    let (c, a) = (&m.cpu_time, &m.solve_time_all);
    eprintln!(
        "  processor time per tick: median {:.2} ms, p99 {:.2} ms, max {:.2} ms; every tick (the first included): p99 {:.2} ms",
        c.median * 1e3,
        c.p99 * 1e3,
        c.max * 1e3,
        a.p99 * 1e3
    );
    eprintln!(
        "  plant loop residual max {:.1e} m (drift before projection {:.1e} m); efforts outside the limits before clamping: {:.1e} (relative)",
        m.max_loop_residual, m.max_loop_drift, m.max_limit_excess
    );
    if m.rejected_steps > 0 {
        eprintln!(
            "  {} of {} ticks rejected their step (failed QP or efforts outside the limits)",
            m.rejected_steps, m.ticks
        );
    }
    let usage: Vec<String> = m
        .effort_usage
        .iter()
        .filter_map(|(n, u)| u.filter(|&u| u > 0.5).map(|u| format!("{n} {u:.3}")))
        .collect();
    eprintln!("  largest |effort| / limit (above 0.5): {}", usage.join(", "));
}
