//! The LNMPC solver and guidance step do not allocate after construction: a counting global allocator
//! (this test binary only) sees zero allocations over closed-loop-like warm-started solves.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use vrp_guidance::guidance::{Guidance, GuidanceContext, LnmpcGuidance, LyapunovGains, Reference};
use vrp_guidance::path::{Circle, Path};
use vrp_guidance::solver::{InitialGuess, LnmpcSettings, LnmpcSolver, OcpParams, OcpProblem};
use vrp_guidance::vrp::VrpErrors;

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
fn solve_and_guidance_step_do_not_allocate() {
    let mut solver = LnmpcSolver::new(LnmpcSettings::default()).unwrap();
    let psid = vec![0.5 / 30.0; 50];
    let mut chi = [9.2, 0.0, 1.5];
    // One solve before counting: the first call into the standard library's clock may set up
    // process-wide state once; what matters is that steps allocate nothing.
    let warm = OcpProblem {
        chi0: chi,
        psid_dot: &psid,
        params: OcpParams::default(),
        prev_inputs: &[],
    };
    solver.solve(&warm, InitialGuess::Auxiliary).unwrap();
    let before = allocs();
    for k in 0..20 {
        let prob = OcpProblem {
            chi0: chi,
            psid_dot: &psid,
            params: OcpParams::default(),
            prev_inputs: &[],
        };
        let g = if k == 0 {
            InitialGuess::Auxiliary
        } else {
            InitialGuess::Shifted
        };
        solver.solve(&prob, g).unwrap();
        chi = solver.predicted_states()[1];
    }
    let solver_allocs = allocs() - before;

    let c = Circle::new([0.0, 0.0], 30.0).unwrap();
    let mut law = LnmpcGuidance::new(LnmpcSettings::default(), LyapunovGains::default()).unwrap();
    let before = allocs();
    for k in 0..20 {
        let zeta = 0.01 * k as f64;
        let ctx = GuidanceContext {
            t: 0.1 * k as f64,
            dt: 0.1,
            eta: [0.0; 3],
            nu: [0.0; 3],
            path: &c,
            zeta,
            point: c.eval(zeta),
            reference: Reference::default(),
            beta_hat: 0.0,
            errors: VrpErrors {
                x_e: 3.0 - 0.1 * k as f64,
                y_e: 1.0,
                psi_e: 0.3,
                ..Default::default()
            },
            input_box: Default::default(),
        };
        law.step(&ctx);
    }
    let law_allocs = allocs() - before;
    assert_eq!(
        solver_allocs, 0,
        "solver allocated {solver_allocs} times in 20 solves"
    );
    assert_eq!(
        law_allocs, 0,
        "guidance law allocated {law_allocs} times in 20 steps"
    );
}
