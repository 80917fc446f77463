//! Tyre model: radial spring–damper with lift-off, Pacejka Magic Formula 5.2 for
//! longitudinal and lateral force with load dependence and combined slip (no camber,
//! no aligning moment), first-order transient slip (relaxation lengths), rolling
//! resistance. Pure physics: no rapier types.
//!
//! Frames: at the contact point, `x` along the wheel heading in the road plane, `y` to the
//! left in the road plane, `z` the road normal. Slip: `κ = (ωR − V_x)/|V_x|` (driving
//! positive), `α = atan(V_y / |V_x|)`; the lateral force opposes `α`. The book's lateral
//! coefficients carry its own sign convention (negative `PDY1`, `PKY1`); their magnitudes
//! are used with the force directed against the slip.
//!
//! Reference data: Pacejka, "Tyre and Vehicle Dynamics", 2nd ed. (2006), Table A3.1
//! (205/60R15), as restated in `../shared/notes/references.md`.

use std::path::Path;

use serde::Deserialize;

/// Tyre parameters (validated, SI).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TireParams {
    /// Description.
    #[serde(default)]
    pub description: String,
    /// Unloaded radius R0, m.
    pub unloaded_radius_m: f64,
    /// Radial stiffness, N/m.
    pub vertical_stiffness_n_m: f64,
    /// Radial damping, N·s/m.
    pub vertical_damping_n_s_m: f64,
    /// Nominal load Fz0, N.
    pub nominal_load_n: f64,
    /// Rolling resistance coefficient (moment = f·Fz·R0).
    pub rolling_resistance_coefficient: f64,
    /// Longitudinal relaxation length, m.
    pub relaxation_length_longitudinal_m: f64,
    /// Lateral relaxation length, m.
    pub relaxation_length_lateral_m: f64,
    /// Below this speed the slip denominators are held and slip damping fades in, m/s.
    pub low_speed_m_s: f64,
    /// Magic Formula coefficients (PCX1 … RCY1), dimensionless.
    pub pcx1: f64,
    #[allow(missing_docs)]
    pub pdx1: f64,
    #[allow(missing_docs)]
    pub pdx2: f64,
    #[allow(missing_docs)]
    pub pex1: f64,
    #[allow(missing_docs)]
    pub pex2: f64,
    #[allow(missing_docs)]
    pub pex3: f64,
    #[allow(missing_docs)]
    pub pkx1: f64,
    #[allow(missing_docs)]
    pub pkx2: f64,
    #[allow(missing_docs)]
    pub pkx3: f64,
    #[allow(missing_docs)]
    pub pcy1: f64,
    #[allow(missing_docs)]
    pub pdy1: f64,
    #[allow(missing_docs)]
    pub pdy2: f64,
    #[allow(missing_docs)]
    pub pey1: f64,
    #[allow(missing_docs)]
    pub pey2: f64,
    #[allow(missing_docs)]
    pub pky1: f64,
    #[allow(missing_docs)]
    pub pky2: f64,
    #[allow(missing_docs)]
    pub rbx1: f64,
    #[allow(missing_docs)]
    pub rbx2: f64,
    #[allow(missing_docs)]
    pub rcx1: f64,
    #[allow(missing_docs)]
    pub rby1: f64,
    #[allow(missing_docs)]
    pub rby2: f64,
    #[allow(missing_docs)]
    pub rcy1: f64,
}

/// Errors from loading a tyre file.
pub type TireError = crate::input::InputError;

impl TireParams {
    /// Check every value against its physical range (Pacejka, Tyre and Vehicle Dynamics,
    /// 3rd ed., ch. 4 and Appendix 3: passenger-car to truck tyres, with margin); the error
    /// names the file, the key, the value and the range.
    pub fn validate(&self, path: &Path) -> Result<(), TireError> {
        use crate::input::check_range as r;
        let p = self;
        r(
            path,
            "unloaded_radius_m",
            p.unloaded_radius_m,
            0.1,
            1.5,
            "moped to truck tyres",
        )?;
        r(
            path,
            "vertical_stiffness_n_m",
            p.vertical_stiffness_n_m,
            1e4,
            2e7,
            "radial stiffness of real tyres: passenger car about 2e5, truck about 1e6",
        )?;
        r(
            path,
            "vertical_damping_n_s_m",
            p.vertical_damping_n_s_m,
            0.0,
            1e4,
            "carcass damping is a few per cent of critical",
        )?;
        r(
            path,
            "nominal_load_n",
            p.nominal_load_n,
            500.0,
            1e5,
            "Fz0 of scooter to truck tyres",
        )?;
        r(
            path,
            "rolling_resistance_coefficient",
            p.rolling_resistance_coefficient,
            0.0,
            0.05,
            "0.006 to 0.015 on asphalt, at most 0.05 on loose ground",
        )?;
        r(
            path,
            "relaxation_length_longitudinal_m",
            p.relaxation_length_longitudinal_m,
            0.01,
            3.0,
            "measured 0.1 to 1 m",
        )?;
        r(
            path,
            "relaxation_length_lateral_m",
            p.relaxation_length_lateral_m,
            0.01,
            3.0,
            "about 0.5 to 2 unloaded radii",
        )?;
        r(
            path,
            "low_speed_m_s",
            p.low_speed_m_s,
            0.05,
            5.0,
            "fade speed of the low-speed slip damping",
        )?;
        r(
            path,
            "pcx1",
            p.pcx1,
            1.0,
            2.0,
            "Magic Formula shape factor C: a peak exists only for C > 1",
        )?;
        r(
            path,
            "pdx1",
            p.pdx1,
            0.3,
            3.0,
            "peak longitudinal friction coefficient",
        )?;
        r(
            path,
            "pdx2",
            p.pdx2,
            -1.0,
            1.0,
            "load sensitivity of the peak friction",
        )?;
        for (k, v) in [
            ("pex1", p.pex1),
            ("pex2", p.pex2),
            ("pex3", p.pex3),
            ("pey1", p.pey1),
            ("pey2", p.pey2),
        ] {
            r(path, k, v, -10.0, 1.0, "curvature factor E is at most 1")?;
        }
        r(
            path,
            "pkx1",
            p.pkx1,
            5.0,
            100.0,
            "longitudinal slip stiffness over load at Fz0",
        )?;
        r(
            path,
            "pkx2",
            p.pkx2,
            -50.0,
            50.0,
            "load dependence of the slip stiffness",
        )?;
        r(
            path,
            "pkx3",
            p.pkx3,
            -5.0,
            5.0,
            "exponent of the load dependence",
        )?;
        r(
            path,
            "pcy1",
            p.pcy1,
            1.0,
            2.0,
            "Magic Formula shape factor C: a peak exists only for C > 1",
        )?;
        r(
            path,
            "pdy1",
            p.pdy1.abs(),
            0.3,
            3.0,
            "peak lateral friction coefficient (its magnitude; the sign is free)",
        )?;
        r(
            path,
            "pdy2",
            p.pdy2,
            -1.0,
            1.0,
            "load sensitivity of the peak friction",
        )?;
        r(
            path,
            "pky1",
            p.pky1.abs(),
            2.0,
            50.0,
            "cornering stiffness over Fz0 (its magnitude; the sign is free)",
        )?;
        r(
            path,
            "pky2",
            p.pky2,
            0.5,
            10.0,
            "load at the cornering stiffness' maximum over Fz0",
        )?;
        r(
            path,
            "rbx1",
            p.rbx1,
            1.0,
            100.0,
            "combined-slip weighting stiffness",
        )?;
        r(
            path,
            "rby1",
            p.rby1,
            1.0,
            100.0,
            "combined-slip weighting stiffness",
        )?;
        r(
            path,
            "rbx2",
            p.rbx2,
            -100.0,
            100.0,
            "combined-slip weighting slope",
        )?;
        r(
            path,
            "rby2",
            p.rby2,
            -100.0,
            100.0,
            "combined-slip weighting slope",
        )?;
        r(
            path,
            "rcx1",
            p.rcx1,
            0.5,
            2.0,
            "shape of the combined-slip weighting",
        )?;
        r(
            path,
            "rcy1",
            p.rcy1,
            0.5,
            2.0,
            "shape of the combined-slip weighting",
        )?;
        Ok(())
    }

    /// Load and validate a tyre file.
    pub fn load(path: &Path) -> Result<Self, TireError> {
        let text = crate::input::read_text(path)?;
        let p: Self = crate::input::parse_toml(path, &text)?;
        p.validate(path)?;
        Ok(p)
    }

    fn dfz(&self, fz: f64) -> f64 {
        (fz - self.nominal_load_n) / self.nominal_load_n
    }

    /// Longitudinal slip stiffness at load `fz`, N per unit slip.
    pub fn longitudinal_slip_stiffness(&self, fz: f64) -> f64 {
        let d = self.dfz(fz);
        fz * (self.pkx1 + self.pkx2 * d) * (self.pkx3 * d).exp()
    }

    /// Cornering stiffness at load `fz`, N/rad (magnitude).
    pub fn cornering_stiffness(&self, fz: f64) -> f64 {
        (self.pky1
            * self.nominal_load_n
            * (2.0 * (fz / (self.pky2 * self.nominal_load_n)).atan()).sin())
        .abs()
    }

    /// Pure-slip longitudinal force at `kappa`, load `fz`, friction scale `mu`, N.
    pub fn fx_pure(&self, kappa: f64, fz: f64, mu: f64) -> f64 {
        let d = self.dfz(fz);
        let c = self.pcx1;
        let dx = (self.pdx1 + self.pdx2 * d) * mu * fz;
        let e = (self.pex1 + self.pex2 * d + self.pex3 * d * d).min(1.0);
        let k = self.longitudinal_slip_stiffness(fz);
        let b = k / (c * dx + 1e-9);
        let bk = b * kappa;
        dx * (c * (bk - e * (bk - bk.atan())).atan()).sin()
    }

    /// Pure-slip lateral force at `alpha` (rad), load `fz`, friction scale `mu`, N; opposes
    /// `alpha`.
    pub fn fy_pure(&self, alpha: f64, fz: f64, mu: f64) -> f64 {
        let d = self.dfz(fz);
        let c = self.pcy1;
        // The book's signs: μy = PDY1 + PDY2·dfz is negative; its magnitude falls with load.
        let dy = (self.pdy1 + self.pdy2 * d).abs() * mu * fz;
        let e = (self.pey1 + self.pey2 * d).min(1.0);
        let k = self.cornering_stiffness(fz);
        let b = k / (c * dy + 1e-9);
        let ba = b * alpha;
        -dy * (c * (ba - e * (ba - ba.atan())).atan()).sin()
    }

    /// Combined-slip forces (MF 5.2 cosine weighting functions), N.
    pub fn forces_combined(&self, kappa: f64, alpha: f64, fz: f64, mu: f64) -> (f64, f64) {
        let bxa = self.rbx1 * (self.rbx2 * kappa).atan().cos();
        let gxa = (self.rcx1 * (bxa * alpha).atan()).cos();
        let byk = self.rby1 * (self.rby2 * alpha).atan().cos();
        let gyk = (self.rcy1 * (byk * kappa).atan()).cos();
        (
            gxa * self.fx_pure(kappa, fz, mu),
            gyk * self.fy_pure(alpha, fz, mu),
        )
    }
}

/// Per-tyre state: transient slip deflections and the last radial deflection.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TireState {
    /// Longitudinal carcass deflection u, m.
    pub u_m: f64,
    /// Lateral carcass deflection v, m.
    pub v_m: f64,
    /// Radial deflection at the last step, m.
    pub deflection_m: f64,
}

/// Kinematics of one wheel at the contact, in the contact frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactKinematics {
    /// Radial deflection R0 − (height of the wheel centre above the road along the normal), m.
    pub deflection_m: f64,
    /// Wheel centre velocity along the heading, m/s.
    pub vx_m_s: f64,
    /// Wheel centre velocity to the left, m/s.
    pub vy_m_s: f64,
    /// Wheel spin rate about its axle (positive rolling forward), rad/s.
    pub spin_rad_s: f64,
    /// Road friction scale.
    pub friction: f64,
}

/// Tyre output.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TireForces {
    /// Longitudinal force, N.
    pub fx_n: f64,
    /// Lateral force, N.
    pub fy_n: f64,
    /// Normal force, N (≥ 0).
    pub fz_n: f64,
    /// Longitudinal slip used (transient), dimensionless.
    pub kappa: f64,
    /// Slip angle used (transient), rad.
    pub alpha_rad: f64,
    /// Rolling resistance moment about the axle (opposing spin), N·m.
    pub rolling_moment_nm: f64,
    /// Effective rolling radius used, m.
    pub rolling_radius_m: f64,
}

/// One step of the tyre: update the state over `dt_s` and return the forces.
pub fn step(p: &TireParams, state: &mut TireState, k: &ContactKinematics, dt_s: f64) -> TireForces {
    let defl = k.deflection_m;
    let rate = (defl - state.deflection_m) / dt_s;
    state.deflection_m = defl;
    let fz = if defl > 0.0 {
        (p.vertical_stiffness_n_m * defl + p.vertical_damping_n_s_m * rate).max(0.0)
    } else {
        0.0
    };
    let r_e = p.unloaded_radius_m - defl.max(0.0) / 3.0;
    let vsx = k.vx_m_s - k.spin_rad_s * r_e;
    let speed = k.vx_m_s.abs();
    // Implicit Euler of du/dt + |Vx| u/σ = −Vsx (exact for the frozen coefficients).
    let sk = p.relaxation_length_longitudinal_m;
    let sa = p.relaxation_length_lateral_m;
    state.u_m = (state.u_m - dt_s * vsx) / (1.0 + dt_s * speed / sk);
    state.v_m = (state.v_m + dt_s * k.vy_m_s) / (1.0 + dt_s * speed / sa);
    if fz <= 0.0 {
        state.u_m = 0.0;
        state.v_m = 0.0;
        return TireForces {
            rolling_radius_m: r_e,
            ..TireForces::default()
        };
    }
    let kappa = state.u_m / sk;
    let alpha = (state.v_m / sa).atan();
    let (mut fx, mut fy) = p.forces_combined(kappa, alpha, fz, k.friction);
    // Low-speed slip damping, fading out at `low_speed_m_s`, keeps the carcass springs of
    // a standing or slow tyre from ringing.
    let fade = (1.0 - speed / p.low_speed_m_s).max(0.0);
    if fade > 0.0 {
        fx -= fade * p.longitudinal_slip_stiffness(fz) / p.low_speed_m_s * 0.05 * vsx;
        fy -= fade * p.cornering_stiffness(fz) / p.low_speed_m_s * 0.05 * k.vy_m_s;
    }
    let rolling =
        -p.rolling_resistance_coefficient * fz * p.unloaded_radius_m * (k.spin_rad_s / 1.0).tanh();
    TireForces {
        fx_n: fx,
        fy_n: fy,
        fz_n: fz,
        kappa,
        alpha_rad: alpha,
        rolling_moment_nm: rolling,
        rolling_radius_m: r_e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> TireParams {
        TireParams::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tires/pacejka_205_60r15.toml"),
        )
        .unwrap()
    }

    #[test]
    fn magic_formula_reproduces_its_own_stiffness_and_peak() {
        // Independent of the code path: the MF slope at zero slip is B·C·D = K, and the
        // peak of D·sin(C·atan(·)) is D = μ·Fz (for C > 1).
        let p = reference();
        let fz = 4000.0;
        let h = 1e-6;
        let kx = (p.fx_pure(h, fz, 1.0) - p.fx_pure(-h, fz, 1.0)) / (2.0 * h);
        assert!((kx / p.longitudinal_slip_stiffness(fz) - 1.0).abs() < 1e-4);
        let ky = -(p.fy_pure(h, fz, 1.0) - p.fy_pure(-h, fz, 1.0)) / (2.0 * h);
        assert!((ky / p.cornering_stiffness(fz) - 1.0).abs() < 1e-4);
        let peak = (0..2000)
            .map(|i| p.fx_pure(f64::from(i) * 1e-3, fz, 1.0))
            .fold(0.0, f64::max);
        assert!((peak / (p.pdx1 * fz) - 1.0).abs() < 1e-3, "peak {peak}");
        // Combined slip reduces both forces.
        let (fx, fy) = p.forces_combined(0.05, 0.05, fz, 1.0);
        assert!(fx < p.fx_pure(0.05, fz, 1.0) && fy.abs() < p.fy_pure(0.05, fz, 1.0).abs());
    }
}
