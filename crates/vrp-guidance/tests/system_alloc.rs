//! A `GuidanceSystem` step allocates nothing: a counting global allocator (this test binary only)
//! sees zero allocations over LNMPC + AEKF steps, holds, rejected and pose-only measurements.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::system::Measurement;

// Allocations are counted per thread: the test harness runs other tests (and its own bookkeeping) on
// other threads at the same time, and those must not count against the code measured here. The
// counter is a `const`-initialised thread local, so reading it never allocates; `try_with` keeps the
// allocator safe while a thread's locals are being torn down.
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

/// Allocations made so far by the calling thread.
fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

struct Counting;
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}
#[global_allocator]
static A: Counting = Counting;

#[test]
fn guidance_system_steps_do_not_allocate() {
    // The paper's chain: LNMPC (Eq. 39) + AEKF (Eq. 25).
    let scn = Scenario::preset("paper-varying-current").unwrap();
    let mut gs = scn.build_guidance_system().unwrap();
    let m = |t: f64| {
        let th = 0.5 / 30.0 * t;
        let (s, c) = th.sin_cos();
        Measurement::pose(t, 28.0 * c, 28.0 * s, th + 1.5)
            .with_ground_velocity(0.5, 0.1)
            .with_yaw_rate(0.01)
    };
    // One step before counting: the first call into the standard library's clock may set up
    // process-wide state once.
    gs.step(&m(0.0)).unwrap();
    let before = allocs();
    for k in 1..40 {
        let t = 0.1 * k as f64;
        let o = gs.step(&m(t)).unwrap();
        assert!(o.report.law_ran);
        gs.step(&m(t)).unwrap(); // duplicate: rejected
        gs.hold(t + 0.05).unwrap();
        if k % 7 == 0 {
            let p = m(t + 0.07);
            gs.step(&Measurement::pose(p.t, p.x, p.y, p.psi)).unwrap();
        }
    }
    gs.hold(100.0).unwrap(); // stale: safe command
    let n = allocs() - before;
    assert_eq!(n, 0, "{n} allocations in guidance-system steps");
}
