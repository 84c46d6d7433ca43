//! Rotors on one frame (`models/multirotor_ntb5.mo`): the frame's and a rotor's outputs, derivatives
//! and Jacobian, evaluated for every residual and Jacobian of the system, allocate
//! nothing (the assembly's own evaluation is checked in `components/tests/no_alloc.rs`).

use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;
use std::path::PathBuf;

use spindle::model::{load_file, Override};
use spindle_components::BlockJacobian;

/// Counts heap allocations per thread.
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every request is passed on unchanged to the system allocator (only counted on
// the way), so this allocator keeps the system allocator's guarantees.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

/// Counts the entries the block gives.
#[derive(Default)]
struct Count(usize);

impl BlockJacobian for Count {
    fn dy_du(&mut self, _: usize, _: usize, _: f64) {
        self.0 += 1;
    }
    fn dy_dx(&mut self, _: usize, _: usize, _: f64) {
        self.0 += 1;
    }
    fn dx_du(&mut self, _: usize, _: usize, _: f64) {
        self.0 += 1;
    }
    fn dx_dx(&mut self, _: usize, _: usize, _: f64) {
        self.0 += 1;
    }
}

/// The model with five rotors.
fn five_rotors() -> spindle_components::System {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/multirotor_ntb5.mo");
    let ov = [("n", "5"), ("eRotor", "1e-6")].map(|(name, expr)| Override {
        name: name.to_string(),
        expr: expr.to_string(),
    });
    load_file(&path, &ov)
        .unwrap_or_else(|e| panic!("{e}"))
        .system
}

/// Evaluates the block `name` of `sys` (outputs, derivatives, analytic Jacobian) at its
/// start states and inputs on every port, and asserts that nothing is allocated.
fn assert_evaluates_without_allocating(sys: &spindle_components::System, name: &str) {
    let block = sys
        .block(name)
        .unwrap_or_else(|| panic!("the model has {name}"));
    let x: Vec<f64> = block.states().iter().map(|s| s.start).collect();
    let nu: usize = block.inputs().iter().map(|p| p.size).sum();
    let ny: usize = block.outputs().iter().map(|p| p.size).sum();
    // a value on every input, so that every term is exercised
    let u: Vec<f64> = (0..nu).map(|i| 10.0 * ((i % 7) as f64 - 3.0)).collect();
    let (mut y, mut dx) = (vec![0.0; ny], vec![0.0; x.len()]);
    let mut count = Count::default();
    let a0 = allocations();
    let _ = vec![0u8; 8];
    assert!(allocations() > a0, "the allocation counter counts");
    let before = allocations();
    for k in 0..20 {
        let t = 1e-4 * k as f64;
        block.outputs_eval(t, &x, &u, &mut y);
        block.derivatives(t, &x, &u, &mut dx);
        assert!(block.jacobian(t, &x, &u, &mut count), "analytic Jacobian");
    }
    assert_eq!(
        allocations() - before,
        0,
        "{name}: allocations during evaluation"
    );
    assert!(
        count.0 > 20 * nu,
        "{name}: every input enters: {} entries",
        count.0
    );
    assert!(y.iter().chain(&dx).all(|v| v.is_finite()));
}

#[test]
fn the_frame_of_five_rotors_evaluates_without_allocating() {
    assert_evaluates_without_allocating(&five_rotors(), "frame");
}

#[test]
fn a_rotor_on_the_frame_evaluates_without_allocating() {
    assert_evaluates_without_allocating(&five_rotors(), "rotor[1]");
}
