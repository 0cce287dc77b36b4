//! Fault injection for reliability tests: wrappers that make a guidance law, an inner loop or a
//! sideslip observer emit a chosen non-finite (or absurd) value from a chosen call on.
//!
//! The wrappers are generic over the component traits ([`Guidance`], [`InnerLoop`],
//! [`SideslipObserver`]), so every registered component can be tested the same way: wrap it, run the
//! closed loop, and check that the simulator stops with [`crate::sim::SimError::NonFinite`] naming
//! the step and the signal instead of writing a NaN anywhere. Outside the injected calls the wrapped
//! component is untouched (same outputs, same reports), so a fault at call `k` leaves calls `0..k`
//! identical to an unwrapped run.
//!
//! Solver failure / time-out fallbacks of optimisation-based laws are their own hooks; this module
//! only corrupts outputs.

use crate::control::{InnerLoop, InnerLoopContext, InnerLoopReport};
use crate::guidance::{Guidance, GuidanceCommand, GuidanceContext, GuidanceReport};
use crate::model::{NominalModel, Tau};
use crate::observer::{ObserverContext, ObserverReport, SideslipObserver};

/// When and what to inject.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Zero-based index of the component call (guidance step, inner-loop step or observer update)
    /// at which the fault first appears.
    pub at_call: u64,
    /// The value written into the output (NaN, ±∞, or any number).
    pub value: f64,
    /// Which output channel: 0 = first (`u_ref`, surge force, β̂), 1 = second (`r_ref`, yaw torque;
    /// ignored for an observer).
    pub channel: usize,
    /// Keep injecting on every later call (`true`) or only once (`false`).
    pub persistent: bool,
}

impl Fault {
    /// A one-off NaN on channel 0 at call `at_call`.
    pub fn nan_at(at_call: u64) -> Self {
        Self {
            at_call,
            value: f64::NAN,
            channel: 0,
            persistent: false,
        }
    }

    fn fires(&self, call: u64) -> bool {
        call == self.at_call || (self.persistent && call > self.at_call)
    }
}

/// A guidance law whose command is corrupted by a [`Fault`].
pub struct FaultyGuidance {
    inner: Box<dyn Guidance>,
    fault: Fault,
    calls: u64,
}

impl FaultyGuidance {
    /// Wrap `inner`.
    pub fn new(inner: Box<dyn Guidance>, fault: Fault) -> Self {
        Self {
            inner,
            fault,
            calls: 0,
        }
    }
}

impl Guidance for FaultyGuidance {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.calls = 0;
        self.inner.reset();
    }
    fn step(&mut self, ctx: &GuidanceContext<'_>) -> GuidanceCommand {
        let mut c = self.inner.step(ctx);
        if self.fault.fires(self.calls) {
            if self.fault.channel == 0 {
                c.u_ref = self.fault.value;
            } else {
                c.r_ref = self.fault.value;
            }
        }
        self.calls += 1;
        c
    }
    fn report(&self) -> GuidanceReport {
        self.inner.report()
    }
    fn predicted_errors(&self) -> Option<&[[f64; 3]]> {
        self.inner.predicted_errors()
    }
}

/// An inner loop whose force/torque is corrupted by a [`Fault`].
pub struct FaultyInnerLoop {
    inner: Box<dyn InnerLoop>,
    fault: Fault,
    calls: u64,
}

impl FaultyInnerLoop {
    /// Wrap `inner`.
    pub fn new(inner: Box<dyn InnerLoop>, fault: Fault) -> Self {
        Self {
            inner,
            fault,
            calls: 0,
        }
    }
}

impl InnerLoop for FaultyInnerLoop {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.calls = 0;
        self.inner.reset();
    }
    fn step(&mut self, ctx: &InnerLoopContext) -> Tau {
        let mut t = self.inner.step(ctx);
        if self.fault.fires(self.calls) {
            if self.fault.channel == 0 {
                t.surge = self.fault.value;
            } else {
                t.yaw = self.fault.value;
            }
        }
        self.calls += 1;
        t
    }
    fn report(&self) -> InnerLoopReport {
        self.inner.report()
    }
    fn nominal(&self) -> &NominalModel {
        self.inner.nominal()
    }
}

/// A sideslip observer whose β̂ is corrupted by a [`Fault`].
pub struct FaultyObserver {
    inner: Box<dyn SideslipObserver>,
    fault: Fault,
    calls: u64,
    last: f64,
}

impl FaultyObserver {
    /// Wrap `inner`.
    pub fn new(inner: Box<dyn SideslipObserver>, fault: Fault) -> Self {
        Self {
            inner,
            fault,
            calls: 0,
            last: 0.0,
        }
    }
}

impl SideslipObserver for FaultyObserver {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.calls = 0;
        self.last = 0.0;
        self.inner.reset();
    }
    fn update(&mut self, ctx: &ObserverContext) -> f64 {
        let mut b = self.inner.update(ctx);
        if self.fault.fires(self.calls) {
            b = self.fault.value;
        }
        self.calls += 1;
        self.last = b;
        b
    }
    fn beta_hat(&self) -> f64 {
        self.last
    }
    fn report(&self) -> ObserverReport {
        self.inner.report()
    }
}

/// An observer that always estimates β̂ = 0 (a stand-in where a scenario runs none, so the observer
/// path of the simulator can be exercised and fault-injected).
#[derive(Debug, Clone, Copy, Default)]
pub struct ZeroObserver;

impl SideslipObserver for ZeroObserver {
    fn name(&self) -> &'static str {
        "zero"
    }
    fn reset(&mut self) {}
    fn update(&mut self, _: &ObserverContext) -> f64 {
        0.0
    }
    fn beta_hat(&self) -> f64 {
        0.0
    }
}
