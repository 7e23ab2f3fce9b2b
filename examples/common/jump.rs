//! The jump of docs/theory.md §3.1 for the `jumping_leg` example: Fig. 8 (one jump at 50°) and
//! Fig. 9 (the jump height against φ₁ over the Fig. 4 IME curve), as text, JSON and SVG.
//! The study is [`spacearm::studies::jump`]; this file only prints and plots it.
#![allow(dead_code)]

use std::fmt::Write as _;

use serde_json::{Value, json};
use spacearm::studies::jump::{Jump, JumpOptions};

use super::svg::{self, LegendPos, Panel, Shape};

/// Fig. 8's start angle, degrees, and Fig. 9's sweep, degrees.
pub const FIG8_PHI1_DEG: f64 = 50.0;
pub const FIG9_FROM_DEG: f64 = 20.0;
pub const FIG9_TO_DEG: f64 = 85.0;
pub const FIG9_STEP_DEG: f64 = 1.0;

/// Both figures' data.
pub struct Jumps {
    pub opts: JumpOptions,
    pub fig8: Jump,
    pub fig9: Vec<Jump>,
}

impl Jumps {
    pub fn run(opts: JumpOptions) -> Result<Self, String> {
        let fig8 = spacearm::studies::jump::jump(FIG8_PHI1_DEG.to_radians(), &opts, 10).map_err(|e| format!("the Fig. 8 jump failed: {e}"))?;
        let fig9 = spacearm::studies::jump::sweep(FIG9_FROM_DEG, FIG9_TO_DEG, FIG9_STEP_DEG, &opts).map_err(|e| format!("the Fig. 9 sweep failed: {e}"))?;
        Ok(Jumps { opts, fig8, fig9 })
    }

    /// φ₁ (rad) of the highest jump.
    pub fn peak_phi1(&self) -> Option<f64> {
        self.fig9.iter().filter(|j| j.height.is_some()).max_by(|a, b| a.height.unwrap_or(0.0).total_cmp(&b.height.unwrap_or(0.0))).map(|j| j.phi1_start)
    }

    pub fn to_json(&self, ime_peak_phi1: f64) -> Value {
        let j = &self.fig8;
        json!({
            "options": self.opts,
            "fig8": {
                "phi1_start": j.phi1_start,
                "t": j.t, "hip_z": j.hip_z, "phi1": j.phi1, "phi2": j.phi2,
                "normal_force": j.normal_force, "tangential_force": j.tangential_force, "in_contact": j.in_contact,
                "liftoff_time": j.liftoff_time, "liftoff_hip_z": j.liftoff_hip_z, "apex_hip_z": j.apex_hip_z, "apex_time": j.apex_time,
                "height": j.height, "slipped": j.slipped,
                "events": j.events.iter().map(|(t, k)| json!({"time": t, "kind": k})).collect::<Vec<_>>(),
            },
            "fig9": {
                "phi1": self.fig9.iter().map(|j| j.phi1_start).collect::<Vec<_>>(),
                "height": self.fig9.iter().map(|j| j.height).collect::<Vec<_>>(),
                "liftoff_time": self.fig9.iter().map(|j| j.liftoff_time).collect::<Vec<_>>(),
                "slipped": self.fig9.iter().map(|j| j.slipped).collect::<Vec<_>>(),
                "peak_phi1": self.peak_phi1(),
                "ime_peak_phi1": ime_peak_phi1,
            },
        })
    }

    pub fn report(&self, o: &mut String, ime_peak_phi1: f64) {
        let j = &self.fig8;
        let opt = |v: Option<f64>, unit: &str| v.map_or("—".to_string(), |v| format!("{v:.4} {unit}"));
        let _ = writeln!(
            o,
            "\nThe jump (docs/theory.md §3.1; knee {:.0} N·m for {:.3} s, then locked; μ = {}; dt = {} s)",
            self.opts.knee_torque, self.opts.push_time, self.opts.mu, self.opts.dt
        );
        let _ = writeln!(o, "Fig. 8 — one jump from φ₁ = {FIG8_PHI1_DEG:.0}°:");
        let _ = writeln!(
            o,
            "  lift-off at {}, hip at {}; apex {} at {}; jump height {}",
            opt(j.liftoff_time, "s"),
            opt(j.liftoff_hip_z, "m"),
            opt(j.apex_hip_z, "m"),
            opt(j.apex_time, "s"),
            opt(j.height, "m")
        );
        let _ = writeln!(o, "  events: {}", j.events.iter().map(|(t, k)| format!("{k} at {t:.6} s")).collect::<Vec<_>>().join(", "));
        let _ = writeln!(o, "Fig. 9 — jump height against φ₁ ({FIG9_FROM_DEG:.0}°–{FIG9_TO_DEG:.0}° in {FIG9_STEP_DEG:.0}° steps; every 5° shown):");
        let _ = writeln!(o, "  {:>6}  {:>10}  {:>12}  slipped", "φ₁ [°]", "height [m]", "lift-off [s]");
        for s in self.fig9.iter().step_by(5) {
            let _ = writeln!(
                o,
                "  {:>6.0}  {:>10}  {:>12}  {}",
                s.phi1_start.to_degrees(),
                s.height.map_or("—".into(), |h| format!("{h:.4}")),
                s.liftoff_time.map_or("—".into(), |t| format!("{t:.5}")),
                if s.slipped { "yes" } else { "no" }
            );
        }
        match self.peak_phi1() {
            Some(p) => {
                let _ = writeln!(
                    o,
                    "  the jump height peaks at φ₁ = {:.0}° ({p:.3} rad); the IME along +z (Fig. 4) peaks at {:.1}° ({ime_peak_phi1:.3} rad).",
                    p.to_degrees(),
                    ime_peak_phi1.to_degrees()
                );
            }
            None => {
                let _ = writeln!(o, "  no jump left the ground.");
            }
        }
    }

    pub fn fig8(&self) -> (String, Vec<Panel>) {
        let j = &self.fig8;
        let series = |v: &[f64]| j.t.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
        let mut hip = Panel::new("hip height", "t [s]", "z [m]");
        hip.shapes = vec![Shape::line(series(&j.hip_z), svg::BLUE_).label("hip z")];
        hip.legend = Some(LegendPos::UpperLeft);
        let mut ang = Panel::new("joint angles", "t [s]", "angle [rad]");
        ang.shapes = vec![Shape::line(series(&j.phi1), svg::ORANGE_).label("φ₁ (shank from +x)"), Shape::line(series(&j.phi2), svg::GREEN_).label("φ₂ (knee)")];
        ang.legend = Some(LegendPos::UpperRight);
        ang.zero_lines = true;
        // The contact phase only: the forces are zero in flight.
        let end = j.in_contact.iter().rposition(|&c| c).map_or(j.t.len().min(2), |k| (k + 2).min(j.t.len()));
        let mut f = Panel::new("contact force on the foot (contact phase)", "t [s]", "force [N]");
        let cut = |v: &[f64]| j.t[..end].iter().copied().zip(v[..end].iter().copied()).collect::<Vec<_>>();
        f.shapes =
            vec![Shape::line(cut(&j.normal_force), svg::RED_).label("normal f_n"), Shape::line(cut(&j.tangential_force), svg::PURPLE_).label("tangential f_x")];
        f.legend = Some(LegendPos::UpperRight);
        f.zero_lines = true;
        (
            format!(
                "Fig. 8 — one jump from φ₁ = {FIG8_PHI1_DEG:.0}° (knee {:.0} N·m for {:.2} s, then locked; μ = {})",
                self.opts.knee_torque, self.opts.push_time, self.opts.mu
            ),
            vec![hip, ang, f],
        )
    }

    /// Fig. 9, with the Fig. 4 IME curve on a second axis (N, right).
    pub fn fig9(&self, ime_phi1: &[f64], ime_z: &[f64], ime_peak_phi1: f64) -> Panel {
        let pts: Vec<(f64, f64)> = self.fig9.iter().filter_map(|j| j.height.map(|h| (j.phi1_start, h))).collect();
        let top = pts.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-9);
        let ime_top = ime_z.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-9);
        let lo = FIG9_FROM_DEG.to_radians() - 0.05;
        let hi = FIG9_TO_DEG.to_radians() + 0.05;
        let ime: Vec<(f64, f64)> = ime_phi1.iter().zip(ime_z).filter(|(p, _)| **p >= lo && **p <= hi).map(|(&p, &v)| (p, v)).collect();
        let mut panel = Panel::new("", "φ₁ [rad]", "jump height [m]");
        panel.shapes = vec![
            Shape::line(pts, svg::BLUE_).width(3).dots(2).label("jump height (simulated, left)"),
            Shape::line(vec![(ime_peak_phi1, 0.0), (ime_peak_phi1, 1.15 * top)], svg::GREY_).width(1).dashed(),
        ];
        if let Some(p) = self.peak_phi1() {
            panel.shapes.push(Shape::line(vec![(p, 0.0), (p, 1.15 * top)], svg::BLUE_).width(1).dashed());
        }
        panel.range = Some(((lo, hi), (0.0, 1.15 * top)));
        panel.legend = Some(LegendPos::UpperRight);
        panel.secondary = Some(svg::Secondary {
            y_label: "IME length along +z [N]".into(),
            range: (0.0, 1.15 * ime_top),
            shapes: vec![Shape::line(ime, svg::GREY_).dashed().label("IME along +z, Fig. 4 (right)")],
        });
        panel
    }
}
