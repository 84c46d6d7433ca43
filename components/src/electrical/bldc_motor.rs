//! `Electrical.BldcMotor`: a three-phase brushless DC motor with trapezoidal back-EMF,
//! six-step commutation from hall signals, and an averaged PWM inverter on a DC bus.
//!
//! **Phases.** Star-connected phases a, b, c, each with resistance `R` and inductance
//! `L` (the self inductance less the mutual one, as in the usual per-phase equivalent),
//! and a trapezoidal back-EMF
//!
//! ```text
//! e_k = (Ke/2)·ω·F(θe − k·2π/3),   k = 0, 1, 2 (a, b, c),   θe = p·θ
//! F: 0 at θe = 0, rising linearly to +1 at 30°, flat +1 to 150°, falling to −1 at 210°,
//!    flat −1 to 330°, rising to 0 at 360° (120° flat tops, 60° linear flanks)
//! ```
//!
//! `Ke` is the line-to-line back-EMF constant per mechanical rad/s, so the EMF between
//! two phases on their flat tops is `Ke·ω`; in SI the torque constant is the same
//! number, `Kt = Ke` (N·m/A). `p` is the number of pole pairs.
//!
//! **Hall commutation.** Three hall sensors spaced 120° electrical (hall k high while
//! θe − k·120° lies in [30°, 210°)) give a code that is constant over each 60° sector
//! starting at θe = 30° + s·60° and changes one bit per edge; each sector connects the
//! phase whose EMF is on its positive flat top to the upper rail (`high`) and the one on
//! its negative flat top to the lower rail (`low`); the third floats. The sector is held
//! as a state and changed only at the hall edges, which are located as zero crossings of
//! `(θe − θlo)(θhi − θe)/(π/6)²`, positive inside the held sector `[θlo, θhi)` and
//! negative anywhere outside it (six per electrical revolution, at 30°, 90°, …, 330°):
//! the commutation instants are events, not a sampled switch, and a step that would
//! carry the angle over several edges still shows a sign change (a periodic crossing
//! function such as `sin(3·(θe − 30°))` would miss two edges in one step). At an edge
//! the electrical angle is placed exactly on the edge (the root is located to the
//! solver's root tolerance) and wrapped into [30°, 390°), so it stays bounded over any
//! run. The
//! direction of the new sector follows the sign of ω; at standstill no edge is crossed
//! and the sector of the initial angle stays (stall torque with the right sign; an
//! angle exactly on an edge takes the sector ahead of it).
//!
//! **Held branches.** Between events the conducting pair and the branches of its EMF
//! shapes are held with the sector, as a Modelica tool holds relations during
//! continuous integration: within its sector the high phase is on its positive and the
//! low phase on its negative flat top, so the loop EMF is `Ke·ω` there, and a trial step
//! of the integrator past an edge that is not yet located extrapolates the flat tops
//! instead of running the outgoing phase down its flank (which the error control would
//! reject, several times per edge). The solution is the same — the edges are located —
//! and the commutation changes no derivative: only the phase-current, EMF and hall
//! outputs switch, so the integrator keeps its history through it
//! ([`EventContinuity::Smooth`]). The EMF outputs follow the trapezoid.
//!
//! **Commutation** is instantaneous: the current of the outgoing phase passes to the
//! incoming one at the edge (the freewheeling interval of the outgoing phase, of order
//! `L·i/vBus`, is neglected against the 60° sector). One loop current `i` (into the
//! high phase, out of the low one) is therefore the electrical state:
//!
//! ```text
//! 2L·di/dt = d·vBus − 2R·i − (e_high − e_low)
//! τ = Σ_k (Ke/2)·F(θe − k·2π/3)·i_k = e-weighted phase currents,   τ·ω = (e_high − e_low)·i
//! ```
//!
//! **Averaged inverter.** The PWM switching (tens of kHz) is averaged over one switching
//! period: the conducting pair sees `d·vBus`, where `d` is the duty input; the ripple at
//! the switching frequency is not represented. Switching is complementary (synchronous
//! rectification), so the same average holds for either current sign: the drive brakes
//! and returns power to the bus when `Ke·ω > d·vBus`. The duty is **clamped** to [0, 1]
//! (its two limits are zero crossings); a lossless inverter draws `iBus = d·i`, so the
//! electrical power is `vBus·iBus = d·vBus·i`.
//!
//! At a constant speed and duty the current settles to `(d·vBus − Ke·ω)/(2R)` with the
//! time constant `L/R`: the torque is `Kt·(d·vBus − Ke·ω)/R_term` with the terminal
//! (line-to-line) resistance `R_term = 2R`, the no-load speed is `d·vBus/Ke`, and the
//! bus power is the shaft power plus the copper loss `2R·i²` (plus the change of the
//! magnetic energy `L·i²`).
//!
//! **Defaults: the Koford drive of the Preuss rig,** rated "55 oz-in at 51,000 rpm
//! (1684 W)". 55 oz-in at 51,000 rpm is 2,074 W of shaft power, so the two figures
//! disagree (1,684 W at 51,000 rpm would be 44.6 oz-in). The defaults reproduce the
//! torque and the speed, the two quantities the rating states directly and the ones a
//! run-up depends on: at full duty on a 48 V bus, `Ke = 7.5 mV·s/rad` (no-load speed
//! 61,100 rpm) and `R = 76.7 mΩ` per phase give 0.3884 N·m = 55.0 oz-in at 51,000 rpm.
//! The bus voltage, `Ke`, `R`, `L` and the pole count are **not given in the thesis**:
//! they are one consistent choice for a two-pole high-speed motor.

use std::f64::consts::{FRAC_PI_3, FRAC_PI_6, TAU};

use crate::block::{
    Block, BlockClass, BlockJacobian, BlockType, EventContinuity, Feedthrough, Interface, PortSpec,
    StateSpec,
};
use crate::params::ParamError;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<BldcMotor>();

crate::params! {
    /// Parameters of [`BldcMotor`].
    pub struct BldcMotorParams {
        vBus: Real = 48.0, "V", "DC bus voltage of the inverter (not given in the thesis; default 48 V)" => positive();
        Ke: Real = 7.5e-3, "V.s/rad", "line-to-line back-EMF constant per mechanical rad/s, equal to the torque \
             constant Kt in N·m/A (default: 55 oz-in at 51,000 rpm at full duty)" => positive();
        R: Real = 0.0767, "Ohm", "resistance of one phase (terminal resistance 2R; default 76.7 mΩ)" => positive();
        L: Real = 30e-6, "H", "inductance of one phase, self less mutual (terminal inductance 2L; \
             default 30 µH)" => positive();
        polePairs: Real = 1.0, "1", "number of pole pairs p (θe = p·θ; a whole number)" => range(1.0, 64.0);
        i0: Real = 0.0, "A", "initial loop current";
        phi0: Real = 0.0, "rad", "initial mechanical rotor angle (sets the initial hall sector)";
    }
}

/// Built motor.
pub struct BldcMotor {
    interface: Interface,
    v_bus: f64,
    ke: f64,
    r: f64,
    l: f64,
    pole_pairs: f64,
}

// Input indices.
const U_DUTY: usize = 0;
const U_W: usize = 1;

// State indices.
const X_I: usize = 0;
const X_THETA: usize = 1;
const X_SECTOR: usize = 2;

// Output offsets.
const Y_TAU: usize = 0;
const Y_I: usize = 1;
const Y_IBUS: usize = 4;
const Y_POWER: usize = 5;
const Y_COPPER: usize = 6;
const Y_EMF: usize = 7;
const Y_HALL: usize = 10;

/// Zero-crossing indices.
const ZC_COMMUTATION: usize = 0;

/// (high, low) phase of each hall sector; sector s spans θe ∈ [30° + s·60°, 90° + s·60°).
const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (1, 2), (1, 0), (2, 0), (2, 1)];

impl BlockClass for BldcMotor {
    const NAME: &'static str = "Electrical.BldcMotor";
    const DESCRIPTION: &'static str =
        "Three-phase brushless DC motor: R, L and trapezoidal back-EMF per phase, \
         six-step hall commutation (commutation instants as zero-crossing events), \
         averaged PWM inverter on a DC bus with a duty input; torque, phase currents, \
         bus current and power out";
    type Params = BldcMotorParams;

    fn build(p: &BldcMotorParams, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        Ok(Box::new(BldcMotor::new(p, interface)?))
    }
}

/// The trapezoidal back-EMF shape F(θe) of one phase, period 2π, values in [−1, 1].
pub fn trapezoid(theta_e: f64) -> f64 {
    let t = theta_e.rem_euclid(TAU);
    let flank = FRAC_PI_6;
    if t < flank {
        t / flank
    } else if t <= 5.0 * flank {
        1.0
    } else if t < 7.0 * flank {
        1.0 - (t - 5.0 * flank) / flank
    } else if t <= 11.0 * flank {
        -1.0
    } else {
        -1.0 + (t - 11.0 * flank) / flank
    }
}

/// dF/dθe of [`trapezoid`]: ±6/π on the flanks, 0 on the flat tops.
pub fn trapezoid_slope(theta_e: f64) -> f64 {
    let t = theta_e.rem_euclid(TAU);
    let flank = FRAC_PI_6;
    if t < flank || t > 11.0 * flank {
        1.0 / flank
    } else if t > 5.0 * flank && t < 7.0 * flank {
        -1.0 / flank
    } else {
        0.0
    }
}

/// The hall sector (0–5) of an electrical angle; an angle on an edge takes the sector
/// ahead of it.
pub fn sector_of(theta_e: f64) -> usize {
    let s = ((theta_e - FRAC_PI_6).rem_euclid(TAU) / FRAC_PI_3).floor();
    (s as usize).min(5)
}

/// Lower edge of sector `s` in the wrapped range [30°, 390°).
fn sector_start(s: usize) -> f64 {
    FRAC_PI_6 + s as f64 * FRAC_PI_3
}

impl BldcMotor {
    pub fn new(p: &BldcMotorParams, interface: Interface) -> Result<Self, ParamError> {
        let pole_pairs = *p.polePairs;
        if pole_pairs.fract() != 0.0 {
            return Err(p.polePairs.error(format!(
                "must be a whole number of pole pairs (got {pole_pairs})"
            )));
        }
        let theta0 = pole_pairs * *p.phi0;
        let sector0 = sector_of(theta0);
        // the wrapped angle of the initial sector, in [30°, 390°)
        let theta0 = sector_start(sector0) + (theta0 - sector_start(sector0)).rem_euclid(TAU);
        let i_nominal = (*p.vBus / (2.0 * *p.R)).abs() * 0.1;
        let phases = |name: &str, unit: &str, what: &str| {
            PortSpec::vector(name, 3, unit, &format!("{what} [a, b, c]"))
        };
        let interface = interface
            .input(PortSpec::scalar(
                "duty",
                "1",
                "PWM duty cycle d, clamped to [0, 1]",
            ))
            .input(PortSpec::scalar(
                "w",
                "rad/s",
                "mechanical rotor speed ω (drives the back-EMF and the hall angle)",
            ))
            .output(PortSpec::scalar(
                "tau",
                "N.m",
                "electromagnetic torque on the rotor",
            ))
            .output(phases("i", "A", "phase currents, positive into the phase"))
            .output(PortSpec::scalar(
                "iBus",
                "A",
                "DC bus current (averaged, d·i)",
            ))
            .output(PortSpec::scalar(
                "power",
                "W",
                "electrical power drawn from the DC bus, vBus·iBus",
            ))
            .output(PortSpec::scalar(
                "lossCopper",
                "W",
                "copper loss in the two conducting phases, 2R·i²",
            ))
            .output(phases("emf", "V", "phase back-EMFs"))
            .output(phases("hall", "1", "hall sensor signals (0 or 1)"))
            .state(
                StateSpec::new(
                    "i",
                    "A",
                    "loop current, into the high phase and out of the low phase",
                    *p.i0,
                )
                .nominal(i_nominal),
            )
            .state(
                StateSpec::new(
                    "thetaE",
                    "rad",
                    "electrical rotor angle, wrapped into [30°, 390°) at the hall edges",
                    theta0,
                )
                .nominal(std::f64::consts::PI),
            )
            .state(StateSpec::new(
                "sector",
                "1",
                "hall sector 0–5 (held between commutation events)",
                sector0 as f64,
            ))
            .zero_crossing(
                "commutation",
                "(θe − θlo)(θhi − θe)/(π/6)² over the held sector [θlo, θhi): a hall edge, \
                 six per electrical revolution",
            )
            .zero_crossing("dutyHigh", "duty − 1: the duty reaches its upper clamp")
            .zero_crossing("dutyLow", "duty: the duty reaches its lower clamp");
        Ok(Self {
            interface,
            v_bus: *p.vBus,
            ke: *p.Ke,
            r: *p.R,
            l: *p.L,
            pole_pairs,
        })
    }

    /// Torque constant Kt = Ke (N·m/A).
    pub fn kt(&self) -> f64 {
        self.ke
    }

    /// The conducting (high, low) phases of the held sector.
    fn pair(x: &[f64]) -> (usize, usize) {
        PAIRS[(x[X_SECTOR].round().clamp(0.0, 5.0)) as usize]
    }

    /// The EMF shape of every phase at the held electrical angle.
    fn shapes(x: &[f64]) -> [f64; 3] {
        let th = x[X_THETA];
        [0.0, 1.0, 2.0].map(|k| trapezoid(th - k * TAU / 3.0))
    }

    /// The EMF slope dF/dθe of every phase at the held electrical angle.
    fn shape_slopes(x: &[f64]) -> [f64; 3] {
        let th = x[X_THETA];
        [0.0, 1.0, 2.0].map(|k| trapezoid_slope(th - k * TAU / 3.0))
    }

    /// EMF of the conducting loop per unit speed, (Ke/2)·(F_high − F_low) = Ke: in its
    /// sector the high phase is on its positive and the low phase on its negative flat
    /// top. The branches are held with the sector (see the module docs), so a trial step
    /// of the integrator past an edge not yet located sees no flank.
    fn loop_emf_constant(&self) -> f64 {
        self.ke
    }
}

impl Block for BldcMotor {
    fn interface(&self) -> &Interface {
        &self.interface
    }
    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::Pairs(vec![
            (Y_IBUS, U_DUTY),
            (Y_POWER, U_DUTY),
            (Y_EMF, U_W),
            (Y_EMF + 1, U_W),
            (Y_EMF + 2, U_W),
        ])
    }
    fn outputs_eval(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let d = u[U_DUTY].clamp(0.0, 1.0);
        let i = x[X_I];
        let (h, l) = Self::pair(x);
        y[Y_TAU] = self.loop_emf_constant() * i;
        y[Y_I..Y_I + 3].fill(0.0);
        y[Y_I + h] = i;
        y[Y_I + l] = -i;
        y[Y_IBUS] = d * i;
        y[Y_POWER] = self.v_bus * d * i;
        y[Y_COPPER] = 2.0 * self.r * i * i;
        let f = Self::shapes(x);
        for k in 0..3 {
            y[Y_EMF + k] = 0.5 * self.ke * u[U_W] * f[k];
        }
        // hall k is high while θe − k·120° lies in [30°, 210°): edges at the sector edges
        let mid = sector_start(x[X_SECTOR].round().clamp(0.0, 5.0) as usize) + FRAC_PI_6;
        for k in 0..3 {
            let a = (mid - k as f64 * TAU / 3.0).rem_euclid(TAU);
            y[Y_HALL + k] = if (FRAC_PI_6..7.0 * FRAC_PI_6).contains(&a) {
                1.0
            } else {
                0.0
            };
        }
    }
    fn derivatives(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let d = u[U_DUTY].clamp(0.0, 1.0);
        let w = u[U_W];
        let e = self.loop_emf_constant() * w;
        dx[X_I] = (d * self.v_bus - 2.0 * self.r * x[X_I] - e) / (2.0 * self.l);
        dx[X_THETA] = self.pole_pairs * w;
        dx[X_SECTOR] = 0.0;
    }
    fn jacobian(&self, _t: f64, x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        let raw = u[U_DUTY];
        let d = raw.clamp(0.0, 1.0);
        let dd = if raw > 0.0 && raw < 1.0 { 1.0 } else { 0.0 };
        let (i, w) = (x[X_I], u[U_W]);
        let (h, l) = Self::pair(x);
        let k = self.loop_emf_constant();
        let slopes = Self::shape_slopes(x);
        jac.dy_dx(Y_TAU, X_I, k);
        jac.dy_dx(Y_I + h, X_I, 1.0);
        jac.dy_dx(Y_I + l, X_I, -1.0);
        jac.dy_dx(Y_IBUS, X_I, d);
        jac.dy_du(Y_IBUS, U_DUTY, dd * i);
        jac.dy_dx(Y_POWER, X_I, self.v_bus * d);
        jac.dy_du(Y_POWER, U_DUTY, self.v_bus * dd * i);
        jac.dy_dx(Y_COPPER, X_I, 4.0 * self.r * i);
        let f = Self::shapes(x);
        for ph in 0..3 {
            jac.dy_du(Y_EMF + ph, U_W, 0.5 * self.ke * f[ph]);
            jac.dy_dx(Y_EMF + ph, X_THETA, 0.5 * self.ke * w * slopes[ph]);
        }
        let two_l = 2.0 * self.l;
        jac.dx_du(X_I, U_DUTY, self.v_bus * dd / two_l);
        jac.dx_du(X_I, U_W, -k / two_l);
        jac.dx_dx(X_I, X_I, -self.r / self.l);
        jac.dx_du(X_THETA, U_W, self.pole_pairs);
        true
    }
    fn zero_crossings(&self, _t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        let lo = sector_start(x[X_SECTOR].round().clamp(0.0, 5.0) as usize);
        let th = x[X_THETA];
        g[ZC_COMMUTATION] = (th - lo) * (lo + FRAC_PI_3 - th) / (FRAC_PI_6 * FRAC_PI_6);
        g[1] = u[U_DUTY] - 1.0;
        g[2] = u[U_DUTY];
    }
    fn on_event(&self, index: usize, _t: f64, x: &mut [f64], u: &[f64]) -> bool {
        if index != ZC_COMMUTATION || u[U_W] == 0.0 {
            return false;
        }
        // the edge just reached, counted from 30° in 60° steps (any integer)
        let edge = ((x[X_THETA] - FRAC_PI_6) / FRAC_PI_3).round();
        let forward = u[U_W] > 0.0;
        let sector = if forward { edge } else { edge - 1.0 }.rem_euclid(6.0) as usize;
        x[X_SECTOR] = sector as f64;
        x[X_THETA] = sector_start(sector) + if forward { 0.0 } else { FRAC_PI_3 };
        true
    }
    fn event_continuity(&self, index: usize) -> EventContinuity {
        if index == ZC_COMMUTATION {
            // The sector is held constant between edges and the angle only wraps by 2π
            // and snaps onto the located edge. At every edge both conducting phases are
            // on their flat tops before and after (the incoming one starts its top, the
            // outgoing one ends it), so the loop EMF Ke·ω, the current's derivative and
            // the torque are the same functions on both sides: only the phase-current,
            // EMF and hall outputs switch.
            EventContinuity::Smooth
        } else {
            EventContinuity::Switch
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::test_support::{build as build_ty, params_with, real};
    use crate::testbench::{Signal, TestBench};
    use crate::TimeSeries;

    const RPM: f64 = std::f64::consts::PI / 30.0;
    const OZ_IN: f64 = 7.061_551_8e-3;

    /// (Ke, R per phase, L per phase, vBus) of the defaults.
    fn defaults() -> (f64, f64, f64, f64) {
        let p = params_with(&TYPE, &[]);
        let r = |n| p.real(n).unwrap();
        (r("Ke"), r("R"), r("L"), r("vBus"))
    }

    /// The motor at constant speed `w` and duty `d` from rest current, run to `stop`.
    fn run_constant(
        over: &[(&str, f64)],
        w: f64,
        d: f64,
        stop: f64,
    ) -> (TimeSeries, Vec<crate::EventRecord>) {
        let mut bench = TestBench::library("Electrical.BldcMotor", over).unwrap();
        bench
            .input("w", Signal::constant(w))
            .input("duty", Signal::constant(d))
            .tolerance(1e-9, 1e-9)
            .interval(stop / 4000.0);
        let out = bench.run(stop).unwrap();
        (out, bench.events().to_vec())
    }

    /// Mean of a column over [t0, t1] by the trapezoidal rule on the samples.
    fn mean(out: &TimeSeries, name: &str, t0: f64, t1: f64) -> f64 {
        integral(out, name, t0, t1) / (t1 - t0)
    }

    fn integral(out: &TimeSeries, name: &str, t0: f64, t1: f64) -> f64 {
        let c = out.column(name).unwrap();
        let mut s = 0.0;
        for k in 1..out.time.len() {
            let (a, b) = (out.time[k - 1].max(t0), out.time[k].min(t1));
            if b > a {
                s += 0.5 * (c[k - 1] + c[k]) * (b - a);
            }
        }
        s
    }

    #[test]
    fn trapezoid_shape_and_sectors() {
        let deg = std::f64::consts::PI / 180.0;
        for (a, f) in [
            (0.0, 0.0),
            (15.0, 0.5),
            (30.0, 1.0),
            (90.0, 1.0),
            (150.0, 1.0),
            (180.0, 0.0),
            (210.0, -1.0),
            (300.0, -1.0),
            (345.0, -0.5),
            (-15.0, -0.5),
            (720.0 + 90.0, 1.0),
        ] {
            assert!((trapezoid(a * deg) - f).abs() < 1e-12, "F({a}°)");
        }
        assert_eq!(sector_of(30.0 * deg + 1e-12), 0);
        assert_eq!(sector_of(29.0 * deg), 5);
        assert_eq!(sector_of(95.0 * deg), 1);
        assert_eq!(sector_of(-31.0 * deg), 4);
        // in every sector the high phase is on its +1 flat top and the low on −1
        for (s, (h, l)) in PAIRS.iter().enumerate() {
            for frac in [0.0, 0.5, 1.0] {
                let th = sector_start(s) + frac * FRAC_PI_3;
                assert!((trapezoid(th - *h as f64 * TAU / 3.0) - 1.0).abs() < 1e-12);
                assert!((trapezoid(th - *l as f64 * TAU / 3.0) + 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn defaults_reproduce_the_koford_rating() {
        // 55 oz-in at 51,000 rpm at full duty, from the steady-state formula.
        let (ke, r, _, v) = defaults();
        let w = 51_000.0 * RPM;
        let torque = ke * (v - ke * w) / (2.0 * r);
        assert!(
            (torque - 55.0 * OZ_IN).abs() < 1e-3 * 55.0 * OZ_IN,
            "{torque}"
        );
    }

    #[test]
    fn steady_torque_at_constant_speed_and_duty() {
        // T = Kt·(d·V − Ke·ω)/R_term, R_term = 2R, averaged over one commutation period
        // after the L/R transient; two pole counts, motoring and braking.
        let (ke, r, l, v) = defaults();
        for (p, rpm, d) in [
            (1.0, 51_000.0, 1.0),
            (2.0, 30_000.0, 0.7),
            (1.0, 40_000.0, 0.5),
        ] {
            let w = rpm * RPM;
            let sector_time = FRAC_PI_3 / (p * w);
            let stop = 20.0 * l / r + 7.0 * sector_time;
            let (out, _) = run_constant(&[("polePairs", p)], w, d, stop);
            let expect = ke * (d * v - ke * w) / (2.0 * r);
            let got = mean(&out, "tau", stop - sector_time, stop);
            assert!(
                (got - expect).abs() < 0.01 * expect.abs(),
                "p = {p}, {rpm} rpm, d = {d}: {got} vs {expect}"
            );
        }
    }

    #[test]
    fn six_commutations_per_electrical_revolution_at_the_hall_edges() {
        for p in [1.0, 3.0] {
            let w = 20_000.0 * RPM;
            let revs = 2.0;
            let stop = revs * TAU / (p * w) + 1e-9;
            let (out, events) = run_constant(&[("polePairs", p)], w, 0.8, stop);
            let times: Vec<f64> = events
                .iter()
                .filter(|e| e.fired.contains(&ZC_COMMUTATION))
                .map(|e| e.t)
                .collect();
            assert_eq!(times.len(), 12, "p = {p}: {times:?}");
            for (k, t) in times.iter().enumerate() {
                // edges at θe = 30° + k·60°, θe = p·ω·t from θe = 0
                let expect = (FRAC_PI_6 + k as f64 * FRAC_PI_3) / (p * w);
                assert!((t - expect).abs() < 1e-9, "edge {k}: {t} vs {expect}");
            }
            // the hall code is distinct in each of the six sectors and one bit changes
            // per edge
            let code = |t: f64| {
                (1..=3)
                    .map(|k| out.at(&format!("hall[{k}]"), t))
                    .fold(0.0, |a, h| 2.0 * a + h) as u8
            };
            let seen: Vec<u8> = times[..6]
                .iter()
                .map(|t| code(t + 0.5 * FRAC_PI_3 / (p * w)))
                .collect();
            let mut sorted = seen.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), 6, "{seen:?}");
            for k in 0..6 {
                assert_eq!((seen[k] ^ seen[(k + 1) % 6]).count_ones(), 1, "{seen:?}");
            }
        }
    }

    #[test]
    fn no_load_speed_is_the_bus_voltage_over_ke() {
        // The motor spinning a free inertia J (no load): J·ω̇ = τ. The terminal speed is
        // d·V/Ke; the approach is first order with the mechanical time constant
        // J·2R/Ke², so after 12 of them the speed is within 1e-5 of it.
        use crate::assembly::{Assembly, PortRef};
        let (ke, r, _, v) = defaults();
        let j = 1e-4;
        let tm = j * 2.0 * r / (ke * ke);
        let d = 0.6;
        let mut asm = Assembly::new();
        asm.add_block("motor", build_ty(&TYPE, &[])).unwrap();
        let integrator = &crate::signals::integrator::TYPE;
        asm.add_block("inertia", build_ty(integrator, &[real("k", 1.0 / j)]))
            .unwrap();
        let constant = &crate::signals::constant::TYPE;
        asm.add_block("duty", build_ty(constant, &[real("k", d)]))
            .unwrap();
        asm.connect(PortRef::new("duty", "y"), PortRef::new("motor", "duty"))
            .unwrap();
        asm.connect(PortRef::new("motor", "tau"), PortRef::new("inertia", "u"))
            .unwrap();
        asm.connect(PortRef::new("inertia", "y"), PortRef::new("motor", "w"))
            .unwrap();
        let system = asm.build().unwrap();
        let mut opts = crate::simulation::solver_options(&system, 1e-8);
        opts.max_steps = 2_000_000;
        let mut sim = crate::Simulation::new(system, 0.0, opts).unwrap();
        let stop = 12.0 * tm;
        let out = sim.run(stop, stop / 200.0, None, None).unwrap();
        let w_end = out.last("inertia.y");
        let w0 = d * v / ke;
        assert!((w_end - w0).abs() < 0.01 * w0, "{w_end} vs {w0}");
        assert!((w_end - w0).abs() < 1e-4 * w0, "{w_end} vs {w0}");
        // every hall edge on the way was an event: six per revolution (p = 1)
        let revolutions = integral(&out, "inertia.y", 0.0, stop) / TAU;
        let commutations = sim
            .events()
            .iter()
            .filter(|e| e.fired.contains(&ZC_COMMUTATION))
            .count() as f64;
        assert!(
            (commutations - 6.0 * revolutions).abs() <= 1.0,
            "{commutations} commutations in {revolutions} revolutions"
        );
    }

    #[test]
    fn bus_power_is_shaft_power_plus_copper_loss() {
        // At steady state: vBus·iBus = τ·ω + 2R·i² (0.5 %); over a transient from zero
        // current, the energies balance with the magnetic energy L·i² added.
        let (_, r, l, _) = defaults();
        let w = 45_000.0 * RPM;
        let stop = 30.0 * l / r;
        let (out, _) = run_constant(&[], w, 0.95, stop);
        let t1 = stop - FRAC_PI_3 / w;
        let pe = mean(&out, "power", t1, stop);
        let pm = mean(&out, "tau", t1, stop) * w;
        let pc = mean(&out, "lossCopper", t1, stop);
        assert!(
            (pe - pm - pc).abs() < 0.005 * pe.abs(),
            "{pe} vs {pm} + {pc}"
        );
        let e_el = integral(&out, "power", 0.0, stop);
        let e_m = integral(&out, "tau", 0.0, stop) * w;
        let e_c = integral(&out, "lossCopper", 0.0, stop);
        let i_end = out.last("i[1]").abs().max(out.last("i[2]").abs());
        let e_l = l * i_end * i_end;
        assert!(
            (e_el - e_m - e_c - e_l).abs() < 0.005 * e_el.abs(),
            "{e_el} vs {e_m} + {e_c} + {e_l}"
        );
    }

    #[test]
    fn standstill_gives_stall_torque_without_commutating() {
        // ω = 0: no hall edge is crossed, the sector of the initial angle holds and the
        // current settles to d·V/(2R).
        let (ke, r, l, v) = defaults();
        let stop = 20.0 * l / r;
        for phi0 in [0.0, FRAC_PI_6, 1.0] {
            let (out, events) = run_constant(&[("phi0", phi0)], 0.0, 0.1, stop);
            assert!(events.iter().all(|e| e.fired.is_empty()));
            let stall = ke * 0.1 * v / (2.0 * r);
            assert!((out.last("tau") - stall).abs() < 1e-6 * stall);
        }
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        use crate::rotors::test_support::check_jacobian;
        let b = build_ty(&TYPE, &[]);
        // flat tops, a floating phase on its flank, motoring and braking, both clamps
        for (i, th, d, w) in [
            (20.0, 1.0, 0.5, 3000.0),
            (-5.0, 2.9, 0.8, 6000.0),
            (3.0, 4.5, 0.3, -200.0),
            (1.0, 5.9, 1.4, 100.0),
            (1.0, 0.7, -0.2, 100.0),
        ] {
            let x = [i, th, sector_of(th) as f64];
            check_jacobian(b.as_ref(), 0.0, &x, &[d, w], 1e-6);
        }
    }

    #[test]
    fn duty_outside_zero_to_one_is_clamped() {
        let b = build_ty(&TYPE, &[]);
        let (ke, r, l, v) = defaults();
        let x = [10.0, 1.0, sector_of(1.0) as f64];
        let mut d_hi = [0.0; 3];
        let mut d_one = [0.0; 3];
        b.derivatives(0.0, &x, &[3.0, 100.0], &mut d_hi);
        b.derivatives(0.0, &x, &[1.0, 100.0], &mut d_one);
        assert_eq!(d_hi[0], d_one[0]);
        let mut d_lo = [0.0; 3];
        b.derivatives(0.0, &x, &[-2.0, 100.0], &mut d_lo);
        assert!((d_lo[0] - (-2.0 * r * 10.0 - ke * 100.0) / (2.0 * l)).abs() < 1e-6);
        let mut y = [0.0; 13];
        b.outputs_eval(0.0, &x, &[-2.0, 100.0], &mut y);
        assert_eq!(y[Y_POWER], 0.0);
        b.outputs_eval(0.0, &x, &[7.0, 100.0], &mut y);
        assert!((y[Y_POWER] - v * 10.0).abs() < 1e-9);
        // non-integer pole pairs are refused, naming the parameter
        let p = params_with(&TYPE, &[real("polePairs", 1.5)]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("polePairs"));
    }
}
