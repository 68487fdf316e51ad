//! `sqp-solve`: the command-line interface.

fn main() -> anyhow::Result<()> {
    println!("sqp-solve {}", env!("CARGO_PKG_VERSION"));
    Ok(())
}
