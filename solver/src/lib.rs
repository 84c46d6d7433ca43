//! `spindle-solver`: a variable-order (1–5), variable-step BDF integrator for
//! linearly implicit systems `M·y′ = f(t, y)` with constant, possibly singular `M`
//! (ODEs and index-1 DAEs).
//!
//! The crate knows nothing of blocks, netlists or FMUs: it sees only a [`DaeSystem`].
//! See `solver/README.md` for the method and the test problems, `BENCHMARKS.md` for the
//! benchmark figures.

// No unsafe code here: the workspace's unsafe code is where it talks to C (FMI,
// signals), in spindle-fmi and the root crate.
#![forbid(unsafe_code)]

pub mod bdf;
pub mod error;
mod init;
mod jacobian;
mod linalg;
mod mass;
mod newton;
pub mod options;
mod roots;
pub mod stats;
pub mod system;

pub use bdf::{Bdf, BdfSnapshot, RootEvent, StepOutcome};
pub use error::{SolverError, SolverErrorKind};
pub use options::{JacobianReuse, LinearSolverChoice, Options, Tolerance};
pub use stats::Stats;
pub use system::{DaeSystem, JacobianSink, MassMatrix, SparsityPattern};
