//! Tyre model: radial spring–damper with lift-off, the Magic Formula 5.2 (MF-Tyre 5.2 /
//! PAC2002, [`mf52`]) for longitudinal and lateral force and aligning moment with load,
//! camber and combined slip, first-order transient slip (relaxation lengths), rolling
//! resistance. Pure physics: no rapier types.
//!
//! Frames: at the contact point, `x` along the wheel heading in the road plane, `y` to the
//! left in the road plane, `z` the road normal (ISO 8855 / TYDEX W-axis, the `.tir`
//! files' own). Slip: `κ = (ωR − V_x)/|V_x|` (driving positive), `α = atan(V_y / |V_x|)`,
//! `γ` the inclination angle about `x`; the Magic Formula is evaluated with the file's
//! coefficients as they are (with PKY1 < 0 a positive α gives a negative Fy).
//!
//! A tyre is a TOML file (`vehicles/tires/*.toml`: the vertical model, relaxation lengths
//! and the MF coefficients under their `.tir` names in lower case) or a `.tir` property
//! file ([`tir`]).
//!
//! A second force model, TMeasy (G. Rill, as Project Chrono implements it: [`tmeasy`]), is
//! selected in a TOML tyre by `model = "tmeasy"` and a `[tmeasy]` section; it is fed
//! `s_x = κ`, `s_y = −tan α` and keeps this module's vertical model, transient slip and
//! rolling resistance ([`TireModel`]).
//!
//! Reference data: Pacejka, "Tyre and Vehicle Dynamics", 2nd ed. (2006), Table A3.1
//! (205/60R15), as restated in `../shared/notes/references.md`.

pub mod mf52;
pub mod tir;
pub mod tmeasy;

use std::path::Path;

use serde::Deserialize;

pub use mf52::{Mf52, Mf52Forces, Slip};
pub use tmeasy::{TMeasy, TMeasyForces};

/// The force model of a tyre: which law turns slip and load into Fx, Fy, Mz.
#[derive(Debug, Clone, PartialEq)]
pub enum TireModel {
    /// Magic Formula 5.2 with the coefficients in [`TireParams::mf`] (the default, and
    /// every `.tir` file).
    MagicFormula,
    /// TMeasy with these coefficients ([`tmeasy`]); [`TireParams::mf`] is then unused
    /// (all coefficients zero). The vertical force adds Chrono's bottoming term.
    TMeasy(Box<TMeasy>),
}

/// Tyre parameters (validated, SI).
#[derive(Debug, Clone, PartialEq)]
pub struct TireParams {
    /// Description.
    pub description: String,
    /// Unloaded radius R0, m.
    pub unloaded_radius_m: f64,
    /// Radial stiffness, N/m.
    pub vertical_stiffness_n_m: f64,
    /// Radial damping, N·s/m.
    pub vertical_damping_n_s_m: f64,
    /// Nominal load Fz0, N.
    pub nominal_load_n: f64,
    /// Rolling resistance coefficient (moment = f·Fz·R0; `.tir` QSY1).
    pub rolling_resistance_coefficient: f64,
    /// Longitudinal relaxation length, m.
    pub relaxation_length_longitudinal_m: f64,
    /// Lateral relaxation length, m.
    pub relaxation_length_lateral_m: f64,
    /// Below this speed the slip denominators are held and slip damping fades in, m/s.
    pub low_speed_m_s: f64,
    /// Magic Formula 5.2 coefficients (FNOMIN and R0 included); used when `model` is
    /// [`TireModel::MagicFormula`].
    pub mf: Mf52,
    /// The force model (default: the Magic Formula).
    pub model: TireModel,
    /// Enveloping contact (tandem elliptical cams); defaults if the section is absent.
    pub enveloping: Enveloping,
}

/// Tandem-cam enveloping parameters (Schmeitz 2004; the MF-Swift `.tir` `[CONTACT_PATCH]`
/// keys of the same names): cam semi-axes `a_e = ellips_length·R0`, `b_e =
/// ellips_height·R0`, exponent `c_e = ellips_order`, cam spacing `l_s = ellips_shift·a`
/// with the contact half-length `a = R0·(q_ra2·ρ/R0 + q_ra1·sqrt(ρ/R0))` at deflection ρ.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Enveloping {
    /// Cam spacing over the contact half-length, p_ls.
    pub ellips_shift: f64,
    /// Cam semi-axis along the road over R0, p_ae.
    pub ellips_length: f64,
    /// Cam semi-axis normal to the road over R0, p_be.
    pub ellips_height: f64,
    /// Superellipse exponent c_e.
    pub ellips_order: f64,
    /// Highest road step the cams search for, m.
    pub ellips_max_step_m: f64,
    /// Square-root term of the contact half-length.
    pub q_ra1: f64,
    /// Linear term of the contact half-length.
    pub q_ra2: f64,
    /// Road sample step under the cams, m.
    pub sample_step_m: f64,
}

impl Default for Enveloping {
    /// MF-Swift's defaults for a passenger-car tyre (ELLIPS_SHIFT 0.8, ELLIPS_LENGTH 1,
    /// ELLIPS_HEIGHT 1, ELLIPS_ORDER 1.8, ELLIPS_MAX_STEP 0.025 m; Q_RA1 0.5, Q_RA2 1:
    /// a 12 cm contact length for the 205/60R15 at 4 kN), road sampled every 1 cm.
    fn default() -> Self {
        Self {
            ellips_shift: 0.8,
            ellips_length: 1.0,
            ellips_height: 1.0,
            ellips_order: 1.8,
            ellips_max_step_m: 0.025,
            q_ra1: 0.5,
            q_ra2: 1.0,
            sample_step_m: 0.01,
        }
    }
}

impl Enveloping {
    /// Check every value against its range; the error names the file and key.
    pub fn validate(&self, path: &Path) -> Result<(), TireError> {
        use crate::input::check_range as r;
        let e = self;
        r(
            path,
            "enveloping.ellips_shift",
            e.ellips_shift,
            0.1,
            3.0,
            "cam spacing over the contact half-length, about 0.8",
        )?;
        r(
            path,
            "enveloping.ellips_length",
            e.ellips_length,
            0.3,
            3.0,
            "cam semi-axis along the road over R0, about 1",
        )?;
        r(
            path,
            "enveloping.ellips_height",
            e.ellips_height,
            0.3,
            3.0,
            "cam semi-axis normal to the road over R0, about 1",
        )?;
        r(
            path,
            "enveloping.ellips_order",
            e.ellips_order,
            1.0,
            4.0,
            "superellipse exponent, about 1.8",
        )?;
        r(
            path,
            "enveloping.ellips_max_step_m",
            e.ellips_max_step_m,
            0.002,
            0.2,
            "highest step searched, about 0.025 m",
        )?;
        r(
            path,
            "enveloping.q_ra1",
            e.q_ra1,
            0.0,
            3.0,
            "square-root term of the contact length",
        )?;
        r(
            path,
            "enveloping.q_ra2",
            e.q_ra2,
            0.0,
            3.0,
            "linear term of the contact length",
        )?;
        r(
            path,
            "enveloping.sample_step_m",
            e.sample_step_m,
            0.001,
            0.02,
            "road sample step under the cams, 1 mm to 2 cm",
        )?;
        if e.q_ra1 + e.q_ra2 <= 0.0 {
            return Err(crate::input::InputError::Invalid {
                path: path.to_path_buf(),
                key: "enveloping.q_ra1".into(),
                value: e.q_ra1.to_string(),
                reason: "q_ra1 and q_ra2 are both zero: the contact would have no length".into(),
            });
        }
        Ok(())
    }
}

/// Errors from loading a tyre file.
pub type TireError = crate::input::InputError;

/// Keys of a TOML tyre besides the MF coefficients.
const TOML_KEYS: [&str; 12] = [
    "description",
    "model",
    "tmeasy",
    "unloaded_radius_m",
    "vertical_stiffness_n_m",
    "vertical_damping_n_s_m",
    "nominal_load_n",
    "rolling_resistance_coefficient",
    "relaxation_length_longitudinal_m",
    "relaxation_length_lateral_m",
    "low_speed_m_s",
    "enveloping",
];

impl TireParams {
    /// Check every value against its physical range (Pacejka, Tyre and Vehicle Dynamics,
    /// 3rd ed., ch. 4 and Appendix 3: passenger-car to truck tyres, with margin); the error
    /// names the file, the key, the value and the range. The MF coefficients are checked
    /// for finiteness and for what the formula needs to make sense (C > 0, a peak
    /// friction, positive slip stiffness, non-zero cornering stiffness at FNOMIN).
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
            200.0,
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
        match &p.model {
            TireModel::MagicFormula => self.validate_mf(path)?,
            TireModel::TMeasy(t) => t.validate(path, p.unloaded_radius_m)?,
        }
        self.enveloping.validate(path)?;
        Ok(())
    }

    /// The Magic Formula part of [`Self::validate`].
    fn validate_mf(&self, path: &Path) -> Result<(), TireError> {
        use crate::input::check_range as r;
        let p = self;
        let bad = |key: &str, v: f64, reason: &str| TireError::Invalid {
            path: path.to_path_buf(),
            key: key.into(),
            value: v.to_string(),
            reason: reason.into(),
        };
        for (k, v) in p.mf.entries() {
            if !v.is_finite() {
                return Err(bad(k, v, "must be a finite number"));
            }
        }
        let m = &p.mf;
        r(
            path,
            "pcx1",
            m.pcx1,
            0.5,
            3.0,
            "Magic Formula shape factor Cx (about 1.6)",
        )?;
        r(
            path,
            "pcy1",
            m.pcy1,
            0.5,
            3.0,
            "Magic Formula shape factor Cy (about 1.3)",
        )?;
        r(
            path,
            "pdx1",
            m.pdx1.abs(),
            0.1,
            5.0,
            "peak longitudinal friction (its magnitude)",
        )?;
        r(
            path,
            "pdy1",
            m.pdy1.abs(),
            0.1,
            5.0,
            "peak lateral friction (its magnitude)",
        )?;
        if m.pky2.is_nan() || m.pky2 <= 0.0 {
            return Err(bad(
                "pky2",
                m.pky2,
                "load at the cornering stiffness' maximum over Fz0 must be positive",
            ));
        }
        let fz0 = p.nominal_load_n;
        if m.kx(fz0).is_nan() || m.kx(fz0) <= 0.0 {
            return Err(bad(
                "pkx1",
                m.pkx1,
                "longitudinal slip stiffness at FNOMIN must be positive",
            ));
        }
        // Sign conventions (TYDEX/ISO W-axis, the file's own): κ > 0 driving must give
        // Fx > 0 (Kx > 0, above), and tan α = Vy/|Vx| > 0 must give Fy < 0, a force against
        // the sliding: Ky = ∂Fy/∂α < 0, i.e. PKY1 < 0 (PKY2 > 0 above; By = Ky/(Cy·Dy)
        // makes the sign of PDY1 irrelevant). PKY1 > 0 pushes the tyre further into the
        // slide: every corner diverges.
        if m.ky(fz0, 0.0) > 0.0 {
            return Err(bad(
                "pky1",
                m.pky1,
                "must be negative: in the TYDEX/ISO W-axis a positive slip angle (tan α = Vy/|Vx|) gives a negative lateral force (Ky = ∂Fy/∂α < 0); a positive PKY1 makes the tyre push into the slide (a file written for another axis convention needs its lateral signs converted)",
            ));
        }
        r(
            path,
            "pky3",
            m.pky3,
            -5.0,
            1.9,
            "the cornering stiffness' camber factor 1 - PKY3·|γ| must stay positive up to |γ| = 0.5 rad (about 0 to 1 in published files)",
        )?;
        if m.ky(fz0, 0.0).abs() < 0.5 * fz0 {
            return Err(bad(
                "pky1",
                m.pky1,
                "cornering stiffness at FNOMIN must be at least 0.5 Fz0 per radian",
            ));
        }
        for (k, v) in [
            ("lfzo", m.lfzo),
            ("lmux", m.lmux),
            ("lmuy", m.lmuy),
            ("lky", m.lky),
            ("lkx", m.lkx),
        ] {
            r(path, k, v, 0.01, 100.0, "a scaling factor, about 1")?;
        }
        Ok(())
    }

    /// Load and validate a tyre: a `.tir` property file (by extension) or a TOML file.
    pub fn load(path: &Path) -> Result<Self, TireError> {
        let is_tir = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("tir"));
        if is_tir {
            let t = tir::load(path)?;
            for w in &t.report {
                eprintln!("warning: {}: {w}", path.display());
            }
            return Ok(t.params);
        }
        let text = crate::input::read_text(path)?;
        let table: toml::Table = crate::input::parse_toml(path, &text)?;
        let p = Self::from_table(table, path)?;
        p.validate(path)?;
        Ok(p)
    }

    fn from_table(mut t: toml::Table, path: &Path) -> Result<Self, TireError> {
        let perr = |m: String| TireError::Parse {
            path: path.to_path_buf(),
            message: m,
        };
        let num = |t: &mut toml::Table, k: &str| -> Result<f64, TireError> {
            match t.remove(k) {
                None => Err(perr(format!("missing key `{k}`"))),
                Some(v) => v
                    .as_float()
                    .or_else(|| v.as_integer().map(|x| x as f64))
                    .ok_or_else(|| perr(format!("`{k}` must be a number, got {v}"))),
            }
        };
        let description = match t.remove("description") {
            None => String::new(),
            Some(toml::Value::String(s)) => s,
            Some(v) => return Err(perr(format!("`description` must be a string, got {v}"))),
        };
        let r0 = num(&mut t, "unloaded_radius_m")?;
        let fz0 = num(&mut t, "nominal_load_n")?;
        let mut p = Self {
            description,
            unloaded_radius_m: r0,
            vertical_stiffness_n_m: num(&mut t, "vertical_stiffness_n_m")?,
            vertical_damping_n_s_m: num(&mut t, "vertical_damping_n_s_m")?,
            nominal_load_n: fz0,
            rolling_resistance_coefficient: num(&mut t, "rolling_resistance_coefficient")?,
            relaxation_length_longitudinal_m: num(&mut t, "relaxation_length_longitudinal_m")?,
            relaxation_length_lateral_m: num(&mut t, "relaxation_length_lateral_m")?,
            low_speed_m_s: num(&mut t, "low_speed_m_s")?,
            mf: Mf52::new(fz0, r0),
            model: TireModel::MagicFormula,
            enveloping: Enveloping::default(),
        };
        if let Some(e) = t.remove("enveloping") {
            p.enveloping = e.try_into().map_err(|e: toml::de::Error| {
                perr(format!("[enveloping]: {}", e.to_string().trim_end()))
            })?;
        }
        let model = match t.remove("model") {
            None => "mf52".to_string(),
            Some(toml::Value::String(s)) => s,
            Some(v) => return Err(perr(format!("`model` must be a string, got {v}"))),
        };
        match (model.as_str(), t.remove("tmeasy")) {
            ("mf52", None) => {}
            ("mf52", Some(_)) => {
                return Err(perr(
                    "a [tmeasy] section is given but `model` is not \"tmeasy\"".into(),
                ));
            }
            ("tmeasy", None) => {
                return Err(perr("`model = \"tmeasy\"` needs a [tmeasy] section".into()));
            }
            ("tmeasy", Some(v)) => {
                let mut tm: TMeasy = v.try_into().map_err(|e: toml::de::Error| {
                    perr(format!("[tmeasy]: {}", e.to_string().trim_end()))
                })?;
                tm.pn = fz0;
                p.model = TireModel::TMeasy(Box::new(tm));
                if let Some(k) = t.keys().next() {
                    return Err(perr(format!(
                        "unknown key `{k}`: a TMeasy tyre takes {} and the [tmeasy] section",
                        TOML_KEYS.join(", ")
                    )));
                }
            }
            (m, _) => {
                return Err(TireError::Invalid {
                    path: path.to_path_buf(),
                    key: "model".into(),
                    value: m.into(),
                    reason: "the tyre model must be \"mf52\" (the default) or \"tmeasy\"".into(),
                });
            }
        }
        for (k, v) in t {
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|x| x as f64))
                .ok_or_else(|| perr(format!("`{k}` must be a number, got {v}")))?;
            if k.chars().any(|c| c.is_ascii_uppercase()) || !p.mf.set(&k, x) {
                return Err(perr(format!(
                    "unknown key `{k}`: expected one of {} or a Magic Formula 5.2 coefficient \
                     in lower case (pcx1 … ssz4, scaling factors lfzo … lmy)",
                    TOML_KEYS.join(", ")
                )));
            }
        }
        Ok(p)
    }

    /// Contact half-length at radial deflection `deflection_m` (MF-Swift's contact length
    /// law with the enveloping section's q_ra1, q_ra2), m.
    pub fn contact_half_length_m(&self, deflection_m: f64) -> f64 {
        let r0 = self.unloaded_radius_m;
        let rho = (deflection_m / r0).max(1e-4);
        r0 * (self.enveloping.q_ra2 * rho + self.enveloping.q_ra1 * rho.sqrt())
    }

    /// The tandem cams of this tyre at radial deflection `deflection_m`.
    pub fn tandem_cams(&self, deflection_m: f64) -> crate::contact::TandemCams {
        let e = &self.enveloping;
        let r0 = self.unloaded_radius_m;
        crate::contact::TandemCams {
            half_length_m: e.ellips_length * r0,
            half_height_m: e.ellips_height * r0,
            exponent: e.ellips_order,
            spacing_m: (e.ellips_shift * self.contact_half_length_m(deflection_m)).max(1e-3),
            max_step_m: e.ellips_max_step_m,
            sample_step_m: e.sample_step_m,
        }
    }

    /// Longitudinal slip stiffness at load `fz`, N per unit slip.
    pub fn longitudinal_slip_stiffness(&self, fz: f64) -> f64 {
        match &self.model {
            TireModel::MagicFormula => self.mf.kx(fz),
            TireModel::TMeasy(t) => t.longitudinal_slip_stiffness(fz),
        }
    }

    /// The slip model's peak friction coefficient at load `fz` on a road of friction `mu`:
    /// the larger of its longitudinal and lateral peaks over the load (MF: |μx|, |μy| of
    /// the pure-slip curves; TMeasy: FM/Fz of both directions).
    pub fn peak_friction(&self, fz: f64, mu: f64) -> f64 {
        match &self.model {
            TireModel::MagicFormula => self.mf.peak_friction(fz, mu),
            TireModel::TMeasy(t) => {
                let a = t.at_load(fz);
                mu * a.x.fm_n.max(a.y.fm_n) / fz.max(1e-9)
            }
        }
    }

    /// Cornering stiffness at load `fz` (no camber), N/rad (magnitude).
    pub fn cornering_stiffness(&self, fz: f64) -> f64 {
        match &self.model {
            TireModel::MagicFormula => self.mf.ky(fz, 0.0).abs(),
            TireModel::TMeasy(t) => t.cornering_stiffness(fz).abs(),
        }
    }

    /// Pure-slip longitudinal force at `kappa`, load `fz`, friction scale `mu`, N.
    pub fn fx_pure(&self, kappa: f64, fz: f64, mu: f64) -> f64 {
        self.pure_longitudinal(&Slip {
            fz_n: fz,
            kappa,
            alpha_rad: 0.0,
            gamma_rad: 0.0,
            mu,
        })
    }

    /// Pure-slip lateral force at `alpha` (rad), load `fz`, friction scale `mu`, N.
    pub fn fy_pure(&self, alpha: f64, fz: f64, mu: f64) -> f64 {
        self.pure_lateral(&Slip {
            fz_n: fz,
            kappa: 0.0,
            alpha_rad: alpha,
            gamma_rad: 0.0,
            mu,
        })
        .0
    }

    /// Pure longitudinal slip (`s.alpha_rad` ignored) force, N.
    pub fn pure_longitudinal(&self, s: &Slip) -> f64 {
        match &self.model {
            TireModel::MagicFormula => self.mf.fx0(s),
            TireModel::TMeasy(_) => {
                self.forces_combined(&Slip {
                    alpha_rad: 0.0,
                    ..*s
                })
                .fx_n
            }
        }
    }

    /// Pure lateral slip (`s.kappa` ignored) force and aligning moment, N and N·m.
    pub fn pure_lateral(&self, s: &Slip) -> (f64, f64) {
        match &self.model {
            TireModel::MagicFormula => (self.mf.fy0(s), self.mf.mz0(s)),
            TireModel::TMeasy(_) => {
                let f = self.forces_combined(&Slip { kappa: 0.0, ..*s });
                (f.fy_n, f.mz_nm)
            }
        }
    }

    /// Combined-slip forces and aligning moment, W-axis (TMeasy at the static deflection
    /// of the load, which sets its contact length).
    pub fn forces_combined(&self, s: &Slip) -> Mf52Forces {
        match &self.model {
            TireModel::MagicFormula => self.mf.combined(s),
            TireModel::TMeasy(t) => {
                let d = t.static_deflection_m(
                    s.fz_n,
                    self.vertical_stiffness_n_m,
                    self.unloaded_radius_m,
                );
                self.tmeasy_forces(t, s, d)
            }
        }
    }

    /// TMeasy at vsasim's slips (`s_x = κ`, `s_y = −tan α`) and radial deflection
    /// `deflection_m` (Chrono's contact length `2 sqrt(R0 Δz)`).
    fn tmeasy_forces(&self, t: &TMeasy, s: &Slip, deflection_m: f64) -> Mf52Forces {
        let f = t.forces(
            s.kappa,
            -s.alpha_rad.tan(),
            s.fz_n,
            tmeasy::contact_length_m(self.unloaded_radius_m, deflection_m),
            s.mu,
        );
        Mf52Forces {
            fx_n: f.fx_n,
            fy_n: f.fy_n,
            mz_nm: f.mz_nm,
        }
    }

    /// Radial spring force at deflection `deflection_m` (no damping), N: linear, plus
    /// TMeasy's bottoming term for a TMeasy tyre.
    pub fn radial_spring_force_n(&self, deflection_m: f64) -> f64 {
        match &self.model {
            TireModel::MagicFormula => self.vertical_stiffness_n_m * deflection_m,
            TireModel::TMeasy(t) => t.radial_spring_force_n(
                deflection_m,
                self.vertical_stiffness_n_m,
                self.unloaded_radius_m,
            ),
        }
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
    /// Radial deflection rates over the last steps (backward differences), m/s.
    pub deflection_rates: crate::integration::StepRates,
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
    /// Inclination angle of the wheel plane to the road normal (ISO, about the heading),
    /// rad.
    pub camber_rad: f64,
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
    /// Aligning moment about the road normal, N·m.
    pub mz_nm: f64,
    /// Inclination angle used, rad.
    pub camber_rad: f64,
    /// Rolling resistance moment about the axle (opposing spin), N·m.
    pub rolling_moment_nm: f64,
    /// Effective rolling radius used, m.
    pub rolling_radius_m: f64,
}

/// One step of the tyre: update the state over `dt_s` and return the forces.
pub fn step(p: &TireParams, state: &mut TireState, k: &ContactKinematics, dt_s: f64) -> TireForces {
    let defl = k.deflection_m;
    let step_rate = (defl - state.deflection_m) / dt_s;
    let rate = state.deflection_rates.rate_at_step_end(step_rate);
    state.deflection_m = defl;
    let fz = if defl > 0.0 {
        (p.radial_spring_force_n(defl) + p.vertical_damping_n_s_m * rate).max(0.0)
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
    let slip = Slip {
        fz_n: fz,
        kappa,
        alpha_rad: alpha,
        gamma_rad: k.camber_rad,
        mu: k.friction,
    };
    let f = match &p.model {
        TireModel::MagicFormula => p.forces_combined(&slip),
        TireModel::TMeasy(t) => p.tmeasy_forces(t, &slip, defl),
    };
    let (mut fx, mut fy) = (f.fx_n, f.fy_n);
    // Low-speed slip damping, fading out at `low_speed_m_s`, keeps the carcass springs of
    // a standing or slow tyre from ringing.
    let fade = (1.0 - speed / p.low_speed_m_s).max(0.0);
    if fade > 0.0 {
        fx -= fade * p.longitudinal_slip_stiffness(fz) / p.low_speed_m_s * 0.05 * vsx;
        fy -= fade * p.cornering_stiffness(fz) / p.low_speed_m_s * 0.05 * k.vy_m_s;
        // The damping is for a standing tyre's carcass; on a tyre sliding at low speed (a
        // car spinning to a stop) it must not carry the force past the tyre's friction:
        // the resultant is held to the slip model's own peak.
        let cap = p.peak_friction(fz, k.friction) * fz;
        let f = fx.hypot(fy);
        if f > cap {
            fx *= cap / f;
            fy *= cap / f;
        }
    }
    let rolling =
        -p.rolling_resistance_coefficient * fz * p.unloaded_radius_m * (k.spin_rad_s / 1.0).tanh();
    TireForces {
        fx_n: fx,
        fy_n: fy,
        fz_n: fz,
        kappa,
        alpha_rad: alpha,
        mz_nm: f.mz_nm,
        camber_rad: k.camber_rad,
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

    /// Regression: a car spinning to a stop slid its tyres sideways at 5 m/s with almost
    /// no forward speed, and the low-speed slip damping (C_α / v_low · 0.05 · V_y) gave
    /// the TMeasy rear tyre 37 kN on 8 kN of load, which rolled the car. Whatever the
    /// slip velocities, a tyre's force stays within its own peak friction (Coulomb's
    /// bound, μ_peak·F_z).
    #[test]
    fn a_tyre_sliding_at_low_speed_stays_within_its_friction() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in [
            "vehicles/tires/pacejka_205_60r15.toml",
            "vehicles/tires/bmw_e90_tmeasy_rear.toml",
        ] {
            let p = TireParams::load(&root.join(file)).unwrap();
            let mut st = TireState::default();
            let mut worst: f64 = 0.0;
            for _ in 0..200 {
                let k = ContactKinematics {
                    deflection_m: 0.02,
                    vx_m_s: 0.2,
                    vy_m_s: -5.0,
                    spin_rad_s: 0.0,
                    friction: 1.0,
                    camber_rad: 0.0,
                };
                let f = step(&p, &mut st, &k, 1e-3);
                worst = worst.max(f.fx_n.hypot(f.fy_n) / (p.peak_friction(f.fz_n, 1.0) * f.fz_n));
            }
            assert!(
                worst <= 1.0 + 1e-12,
                "{file}: {worst} of the friction limit"
            );
        }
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
        assert!((peak / (p.mf.pdx1 * fz) - 1.0).abs() < 1e-3, "peak {peak}");
        // Combined slip reduces both forces.
        let f = p.forces_combined(&Slip {
            fz_n: fz,
            kappa: 0.05,
            alpha_rad: 0.05,
            gamma_rad: 0.0,
            mu: 1.0,
        });
        assert!(f.fx_n < p.fx_pure(0.05, fz, 1.0) && f.fy_n.abs() < p.fy_pure(0.05, fz, 1.0).abs());
    }
}
