//! `TestBench`: unit-testing one block in isolation.
//!
//! ```ignore
//! let mut bench = TestBench::library("Sensors.EddyCurrent", &[("gain", 7874.0)])?;
//! bench.input("x", Signal::step(0.0, 1e-5));
//! let out = bench.run(0.002)?;
//! assert!((out.last("y") - 7874.0 * 1e-5).abs() < 1e-9);
//! ```

/// An input signal for a test bench.
pub enum Signal {
    Constant(f64),
    /// `offset` before `t0`, `offset + height` from `t0` on.
    Step {
        t0: f64,
        height: f64,
        offset: f64,
    },
    Sine {
        amplitude: f64,
        freq_hz: f64,
        phase: f64,
        offset: f64,
    },
    /// Linear interpolation in (t, value) rows, held constant outside.
    Table(Vec<(f64, f64)>),
    Function(Box<dyn Fn(f64) -> f64 + Send + Sync>),
}

/// A single block with driven inputs, ready to simulate or linearise.
pub struct TestBench {
    _private: (),
}
