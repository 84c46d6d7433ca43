//! `System::rhs`, `roots` and (after its first call) `jacobian` allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System as Heap};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use spindle_components::{Assembly, ParamValue, PortRef};
use spindle_solver::{DaeSystem, JacobianSink};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every request is passed on unchanged to the system allocator (only counted on
// the way), so this allocator keeps the system allocator's guarantees.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { Heap.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { Heap.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's GlobalAlloc contract is passed on unchanged to the system
        // allocator, which made every pointer this counter sees.
        unsafe { Heap.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

struct Sum(f64);
impl JacobianSink for Sum {
    fn add(&mut self, _r: usize, _c: usize, v: f64) {
        self.0 += v;
    }
}

#[test]
fn evaluation_does_not_allocate() {
    let mut asm = Assembly::new();
    let p = |v: &[(&str, f64)]| -> BTreeMap<String, ParamValue> {
        v.iter()
            .map(|(a, b)| (a.to_string(), ParamValue::Real(*b)))
            .collect()
    };
    asm.add_input("w", 1, "rad/s", "", 300.0).unwrap();
    for (n, t, q) in [
        ("r", "Blocks.Sources.Sine", p(&[("f", 5.0)])),
        ("fb", "Blocks.Math.Feedback", p(&[])),
        ("g", "Blocks.Math.Gain", p(&[("k", 3.0)])),
        ("lim", "Blocks.Nonlinear.Limiter", p(&[])),
        ("notch", "Blocks.Continuous.Notch", p(&[])),
        ("pd", "Blocks.Continuous.PDRollOff", p(&[("kd", 0.01)])),
        ("lag", "Blocks.Continuous.FirstOrder", p(&[("T", 0.01)])),
        ("add", "Blocks.Math.Add", p(&[])),
    ] {
        asm.add_from_library(n, t, q).unwrap();
    }
    for (a, b) in [
        ("r.y", "fb.u1"),
        ("fb.y", "g.u"),
        ("g.y", "lim.u"),
        ("lim.y", "notch.u"),
        ("notch.y", "pd.u"),
        ("pd.y", "lag.u"),
        ("lim.y", "add.u1"),
        ("lag.y", "add.u2"),
        ("add.y", "fb.u2"),
    ] {
        let (x, y) = (a.split_once('.').unwrap(), b.split_once('.').unwrap());
        asm.connect(PortRef::new(x.0, x.1), PortRef::new(y.0, y.1))
            .unwrap();
    }
    asm.connect(PortRef::top("w"), PortRef::new("notch", "omega"))
        .unwrap();
    let mut sys = asm.build().unwrap();
    assert!(sys.tear_count() > 0 && sys.root_count() == 2);
    let n = sys.size();
    let y: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
    let mut f = vec![0.0; n];
    let mut g = vec![0.0; sys.root_count()];
    let mut sink = Sum(0.0);
    assert!(sys.jacobian(0.0, &y, &mut sink)); // warm-up: collectors grow once
    let before = ALLOCS.load(Ordering::Relaxed);
    for k in 0..100 {
        let t = 1e-3 * k as f64;
        sys.rhs(t, &y, &mut f);
        sys.roots(t, &y, &mut g);
        sys.jacobian(t, &y, &mut sink);
    }
    let after = ALLOCS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations during evaluation");
    assert!(f.iter().all(|v| v.is_finite()) && sink.0.is_finite());
}
