//! Unit-testing one library block in isolation with the `TestBench` — the snippet from the
//! README, kept compiling (and checked) by `cargo test`, which builds every example.
//!
//! `cargo run --release -p spindle-components --example block_in_isolation`

use spindle_components::{Signal, TestBench};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (k, tau) = (2.0, 0.1);
    let mut bench = TestBench::library("Blocks.Continuous.FirstOrder", &[("k", k), ("T", tau)])?;
    bench.input("u", Signal::step(0.0, 1.0));
    let out = bench.run(1.0)?;
    let exact = k * (1.0 - (-1.0f64 / tau).exp());
    println!(
        "FirstOrder step response at t = 1 s: {} (exact {exact})",
        out.last("y")
    );
    assert!((out.last("y") - exact).abs() < 1e-6);

    let response =
        bench.frequency_response("u", "y", &[1.0 / (2.0 * std::f64::consts::PI * tau)])?;
    let gain_db = response[0].db();
    println!(
        "gain at the corner frequency: {gain_db:.3} dB (exact {:.3} dB)",
        20.0 * (k / 2f64.sqrt()).log10()
    );
    Ok(())
}
