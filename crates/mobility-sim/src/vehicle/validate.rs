//! Range checks of a [`Vehicle`]: every error names the dotted field path and the file.

use std::path::Path;

use super::{
    Aero, Axle, Driveline, Engine, Suspension, TorqueConverter, Transmission, Tyre, Vehicle,
};
use crate::error::{Result, SimError};

/// Collects the first violation with its field path.
struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn finite(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(SimError::field(
                self.path,
                field,
                v,
                "must be a finite number",
            ))
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<()> {
        if self.finite(field, v)? > 0.0 {
            Ok(())
        } else {
            Err(SimError::field(self.path, field, v, "must be > 0"))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<()> {
        if self.finite(field, v)? >= 0.0 {
            Ok(())
        } else {
            Err(SimError::field(self.path, field, v, "must be >= 0"))
        }
    }

    fn within(&self, field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<()> {
        let v = self.finite(field, v)?;
        if v >= lo && v <= hi {
            Ok(())
        } else {
            Err(SimError::field(self.path, field, v, what))
        }
    }

    /// A table of `(x, y)` with finite entries and strictly increasing `x`.
    fn table(&self, field: &str, t: &[(f64, f64)], min_len: usize) -> Result<()> {
        if t.len() < min_len {
            return Err(SimError::field(
                self.path,
                field,
                format!("{} points", t.len()),
                format!("needs at least {min_len} points"),
            ));
        }
        for (k, (x, y)) in t.iter().enumerate() {
            self.finite(&format!("{field}[{k}].0"), *x)?;
            self.finite(&format!("{field}[{k}].1"), *y)?;
            if k > 0 && *x <= t[k - 1].0 {
                return Err(SimError::field(
                    self.path,
                    format!("{field}[{k}].0"),
                    x,
                    "must be strictly increasing",
                ));
            }
        }
        Ok(())
    }
}

impl Vehicle {
    /// Checks every field; the error names the first bad one (e.g. `front.tyre.radius`).
    pub fn validate(&self, path: &Path) -> Result<()> {
        let c = Checker { path };
        c.positive("mass", self.mass)?;
        c.positive("wheelbase", self.wheelbase)?;
        c.positive("track", self.track)?;
        if let Some(t) = self.rear_track {
            c.positive("rear_track", t)?;
        }
        c.within(
            "cog_to_front_axle",
            self.cog_to_front_axle,
            0.0,
            self.wheelbase,
            "must lie between the axles (0..=wheelbase)",
        )?;
        c.positive("cog_height", self.cog_height)?;
        c.positive("ground_clearance", self.ground_clearance)?;
        c.positive("sprung_inertia.roll", self.sprung_inertia.roll)?;
        c.positive("sprung_inertia.pitch", self.sprung_inertia.pitch)?;
        c.positive("sprung_inertia.yaw", self.sprung_inertia.yaw)?;
        axle(&c, "front", &self.front)?;
        axle(&c, "rear", &self.rear)?;
        if !(self.front.driven || self.rear.driven) {
            return Err(SimError::field(
                path,
                "front.driven",
                false,
                "at least one axle must be driven",
            ));
        }
        let sprung = self.sprung_mass();
        if !(sprung > 0.0) {
            return Err(SimError::field(
                path,
                "mass",
                self.mass,
                "must exceed the four unsprung masses",
            ));
        }
        engine(&c, &self.engine)?;
        if let Some(tc) = &self.torque_converter {
            torque_converter(&c, tc)?;
        }
        transmission(&c, &self.transmission)?;
        driveline(&c, &self.driveline)?;
        aero(&c, &self.aero)?;
        Ok(())
    }
}

fn axle(c: &Checker, name: &str, a: &Axle) -> Result<()> {
    c.positive(&format!("{name}.unsprung_mass"), a.unsprung_mass)?;
    tyre(c, &format!("{name}.tyre"), &a.tyre)?;
    suspension(c, &format!("{name}.suspension"), &a.suspension)
}

fn tyre(c: &Checker, p: &str, t: &Tyre) -> Result<()> {
    c.positive(&format!("{p}.radius"), t.radius)?;
    c.positive(&format!("{p}.width"), t.width)?;
    c.positive(&format!("{p}.spin_inertia"), t.spin_inertia)?;
    c.positive(&format!("{p}.vertical_stiffness"), t.vertical_stiffness)?;
    c.non_negative(&format!("{p}.vertical_damping"), t.vertical_damping)?;
    c.positive(&format!("{p}.inflation_pressure"), t.inflation_pressure)?;
    c.within(
        &format!("{p}.rolling_resistance"),
        t.rolling_resistance,
        0.0,
        0.5,
        "must lie in [0, 0.5]",
    )
}

fn suspension(c: &Checker, p: &str, s: &Suspension) -> Result<()> {
    c.positive(&format!("{p}.wheel_rate"), s.wheel_rate)?;
    c.non_negative(&format!("{p}.damping_compression"), s.damping_compression)?;
    c.non_negative(&format!("{p}.damping_rebound"), s.damping_rebound)?;
    c.non_negative(&format!("{p}.bump_travel"), s.bump_travel)?;
    c.non_negative(&format!("{p}.rebound_travel"), s.rebound_travel)?;
    c.table(&format!("{p}.bump_stop"), &s.bump_stop, 1)?;
    for (k, (x, f)) in s.bump_stop.iter().enumerate() {
        c.non_negative(&format!("{p}.bump_stop[{k}].0"), *x)?;
        c.non_negative(&format!("{p}.bump_stop[{k}].1"), *f)?;
    }
    Ok(())
}

fn engine(c: &Checker, e: &Engine) -> Result<()> {
    c.table("engine.torque_curve", &e.torque_curve, 2)?;
    if !e.torque_curve.iter().any(|p| p.1 > 0.0) {
        return Err(SimError::field(
            c.path,
            "engine.torque_curve",
            "no positive torque",
            "needs a positive torque",
        ));
    }
    c.table("engine.friction_curve", &e.friction_curve, 0)?;
    for (k, (_, t)) in e.friction_curve.iter().enumerate() {
        if *t > 0.0 {
            return Err(SimError::field(
                c.path,
                format!("engine.friction_curve[{k}].1"),
                t,
                "losses must be <= 0",
            ));
        }
    }
    c.positive("engine.inertia", e.inertia)?;
    c.non_negative("engine.idle_rpm", e.idle_rpm)
}

fn torque_converter(c: &Checker, tc: &TorqueConverter) -> Result<()> {
    c.table("torque_converter.capacity_factor", &tc.capacity_factor, 2)?;
    c.table("torque_converter.torque_ratio", &tc.torque_ratio, 1)?;
    for (k, (sr, kf)) in tc.capacity_factor.iter().enumerate() {
        c.within(
            &format!("torque_converter.capacity_factor[{k}].0"),
            *sr,
            0.0,
            1.0,
            "speed ratio must lie in [0, 1]",
        )?;
        c.positive(&format!("torque_converter.capacity_factor[{k}].1"), *kf)?;
    }
    for (k, (sr, tr)) in tc.torque_ratio.iter().enumerate() {
        c.within(
            &format!("torque_converter.torque_ratio[{k}].0"),
            *sr,
            0.0,
            1.0,
            "speed ratio must lie in [0, 1]",
        )?;
        c.positive(&format!("torque_converter.torque_ratio[{k}].1"), *tr)?;
    }
    c.non_negative("torque_converter.turbine_inertia", tc.turbine_inertia)
}

fn transmission(c: &Checker, t: &Transmission) -> Result<()> {
    if t.gear_ratios.is_empty() {
        return Err(SimError::field(
            c.path,
            "transmission.gear_ratios",
            "[]",
            "needs at least one gear",
        ));
    }
    for (k, g) in t.gear_ratios.iter().enumerate() {
        c.positive(&format!("transmission.gear_ratios[{k}]"), *g)?;
    }
    c.non_negative("transmission.shift_latency", t.shift_latency)?;
    if let Some(s) = &t.shift_schedule {
        c.positive("transmission.shift_schedule.downshift_rpm", s.downshift_rpm)?;
        if !(s.upshift_rpm > s.downshift_rpm) {
            return Err(SimError::field(
                c.path,
                "transmission.shift_schedule.upshift_rpm",
                s.upshift_rpm,
                "must exceed downshift_rpm",
            ));
        }
    }
    Ok(())
}

fn driveline(c: &Checker, d: &Driveline) -> Result<()> {
    c.positive("driveline.final_drive_ratio", d.final_drive_ratio)?;
    c.within(
        "driveline.efficiency",
        d.efficiency,
        f64::MIN_POSITIVE,
        1.0,
        "must lie in (0, 1]",
    )?;
    c.non_negative("driveline.output_inertia", d.output_inertia)
}

fn aero(c: &Checker, a: &Aero) -> Result<()> {
    c.non_negative("aero.drag_coefficient", a.drag_coefficient)?;
    c.non_negative("aero.frontal_area", a.frontal_area)?;
    c.non_negative("aero.air_density", a.air_density)
}
