//! The viewer's parameters — one model edited three ways: the egui panel,
//! the keyboard toggles, and `--set` scripts (so a scripted change goes
//! through exactly what a panel edit does) — and the panel that shows them
//! with the GPU timings.
//!
//! Invariants: [`Params`] always holds values the renderer accepts (every
//! widget's range is the parameter's documented range, and a script value
//! outside it is an error naming the key); material edits are applied to
//! the prepared scene by the caller when [`Params::take_dirty`] says so.

use std::collections::VecDeque;

use cobble::scene::MaterialParams;
use cobble::{Method, Quality, DEBUG_VIEWS};

/// Timing samples kept for the plot.
pub const HISTORY: usize = 240;

/// Everything the panel edits.
#[derive(Clone, Debug)]
pub struct Params {
    pub method: Method,
    pub quality: Quality,
    pub debug_view: u32,
    /// Scale of the linear radiance before the tone map (starts at the
    /// scene's `exposure`).
    pub exposure: f32,
    /// (name, parameters) per material, scene order.
    pub materials: Vec<(String, MaterialParams)>,
    pub paused: bool,
    /// Animation clock, seconds.
    pub time: f32,
    /// Animation speed factor.
    pub speed: f32,
    pub show_panel: bool,
    /// The panel's right edge in points after the last `ui` (0 without
    /// the panel): the scene's viewport starts there.
    pub panel_right: f32,
    /// One pass through the scene's animation (0: still).
    pub duration: f32,
    materials_dirty: bool,
    /// The panel's `open…` button was pressed (the viewer shows the file
    /// dialog: [`Params::take_open`]).
    open_requested: bool,
}

/// GPU time per pass, newest last, in milliseconds.
#[derive(Default)]
pub struct Timings {
    pub scene: VecDeque<f32>,
    pub ui: VecDeque<f32>,
    /// Dynamic height updates (empty for a static scene).
    pub update: VecDeque<f32>,
    /// Shadow-map passes (empty without shadow maps).
    pub shadow: VecDeque<f32>,
}

impl Timings {
    pub fn push(&mut self, scene: f32, ui: f32, update: Option<f32>, shadow: Option<f32>) {
        for (q, v) in [(&mut self.update, update), (&mut self.shadow, shadow)] {
            if let Some(v) = v {
                if q.len() == HISTORY {
                    q.pop_front();
                }
                q.push_back(v);
            }
        }
        for (q, v) in [(&mut self.scene, scene), (&mut self.ui, ui)] {
            if q.len() == HISTORY {
                q.pop_front();
            }
            q.push_back(v);
        }
    }
}

impl Params {
    pub fn new(
        method: Method,
        quality: Quality,
        materials: Vec<(String, MaterialParams)>,
        duration: f32,
    ) -> Self {
        Params {
            method,
            quality,
            debug_view: 0,
            exposure: 1.0,
            materials,
            paused: false,
            time: 0.0,
            speed: 1.0,
            show_panel: true,
            panel_right: 0.0,
            duration,
            materials_dirty: false,
            open_requested: false,
        }
    }

    /// Whether the panel asked for the file dialog since the last call.
    pub fn take_open(&mut self) -> bool {
        std::mem::take(&mut self.open_requested)
    }

    /// Whether material parameters changed since the last call.
    pub fn take_dirty(&mut self) -> bool {
        std::mem::take(&mut self.materials_dirty)
    }

    pub fn next_method(&mut self, back: bool) {
        let all = Method::ALL;
        let i = all.iter().position(|m| *m == self.method).unwrap_or(0);
        let n = all.len();
        self.method = all[if back { (i + n - 1) % n } else { (i + 1) % n }];
    }

    pub fn next_quality(&mut self) {
        let all = Quality::ALL;
        let i = all.iter().position(|q| *q == self.quality).unwrap_or(0);
        self.quality = all[(i + 1) % all.len()];
    }

    pub fn next_debug_view(&mut self) {
        self.debug_view = (self.debug_view + 1) % DEBUG_VIEWS.len() as u32;
    }

    pub fn toggle_shadows(&mut self) {
        let on = !self.materials.iter().any(|(_, p)| p.shadows);
        for (_, p) in &mut self.materials {
            p.shadows = on;
        }
        self.materials_dirty = true;
    }

    /// Applies `key=value` as a panel edit. Keys: `method`, `quality`,
    /// `debug_view` (index or name), `exposure`, `paused`, `time`, `speed`, `panel`,
    /// and material parameters `[MATERIAL.]PARAM` (all materials without a
    /// name): `depth_scale`, `n_min`, `n_max`, `lod_threshold`,
    /// `lod_band`, `shadow_softening`, `shadows`, `pixel_depth`,
    /// `specular`, `specular_power`.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let bad = |what: &str| format!("--set {key}={value}: {what}");
        let float = || -> Result<f32, String> {
            value
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad("not a finite number"))
        };
        let boolean = || -> Result<bool, String> {
            match value {
                "true" | "on" | "1" => Ok(true),
                "false" | "off" | "0" => Ok(false),
                _ => Err(bad("expected true or false")),
            }
        };
        match key {
            "method" => {
                self.method = *Method::ALL
                    .iter()
                    .find(|m| m.name() == value)
                    .ok_or_else(|| bad("unknown method"))?
            }
            "quality" => {
                self.quality = *Quality::ALL
                    .iter()
                    .find(|q| q.name() == value)
                    .ok_or_else(|| bad("unknown quality"))?
            }
            "debug_view" => {
                self.debug_view = match DEBUG_VIEWS.iter().position(|v| *v == value) {
                    Some(i) => i as u32,
                    None => value
                        .parse::<u32>()
                        .ok()
                        .filter(|v| (*v as usize) < DEBUG_VIEWS.len())
                        .ok_or_else(|| bad(&format!("expected one of {DEBUG_VIEWS:?}")))?,
                }
            }
            "exposure" => {
                self.exposure = Some(float()?)
                    .filter(|e| *e > 0.0 && *e <= 64.0)
                    .ok_or_else(|| bad("must be in (0, 64]"))?
            }
            "paused" => self.paused = boolean()?,
            "panel" => self.show_panel = boolean()?,
            "time" => self.time = float()?.clamp(0.0, 1e6),
            "speed" => self.speed = float()?.clamp(-10.0, 10.0),
            _ => {
                let (material, param) = match key.rsplit_once('.') {
                    Some((m, p)) => (Some(m), p),
                    None => (None, key),
                };
                if let Some(m) = material {
                    if !self.materials.iter().any(|(n, _)| n == m) {
                        return Err(bad("no such material"));
                    }
                }
                let mut touched = false;
                for (name, p) in &mut self.materials {
                    if material.is_some_and(|m| m != name) {
                        continue;
                    }
                    let mut q = p.clone();
                    match param {
                        "depth_scale" => q.depth_scale = float()?,
                        "n_min" => q.n_min = float()? as u32,
                        "n_max" => q.n_max = float()? as u32,
                        "lod_threshold" => q.lod_threshold = float()?,
                        "lod_band" => q.lod_band = float()?,
                        "shadow_softening" => q.shadow_softening = float()?,
                        "shadows" => q.shadows = boolean()?,
                        "pixel_depth" => q.pixel_depth = boolean()?,
                        "specular" => q.specular = float()?,
                        "specular_power" => q.specular_power = float()?,
                        _ => return Err(bad("unknown key")),
                    }
                    q.validate()
                        .map_err(|(field, m)| bad(&format!("{field}: {m}")))?;
                    *p = q;
                    touched = true;
                }
                self.materials_dirty |= touched;
            }
        }
        Ok(())
    }

    /// Draws the panel; returns whether anything changed.
    pub fn ui(&mut self, root: &mut egui::Ui, timings: &Timings, fps: f32) -> bool {
        if !self.show_panel {
            self.panel_right = 0.0;
            return false;
        }
        let before = format!("{self:?}");
        let shown = egui::Panel::left("cobble")
            .resizable(false)
            .default_size(250.0)
            .show(root, |ui| {
                ui.horizontal(|ui| {
                    ui.heading("cobble");
                    if ui.button("open…").on_hover_text("Ctrl+O").clicked() {
                        self.open_requested = true;
                    }
                });
                timings_ui(ui, timings, fps);
                ui.separator();
                self.shading_ui(ui);
                ui.separator();
                self.animation_ui(ui);
                ui.separator();
                let mut dirty = false;
                egui::ScrollArea::vertical().show(ui, |ui| {
                    for (name, p) in &mut self.materials {
                        egui::CollapsingHeader::new(format!("material {name}"))
                            .default_open(true)
                            .show(ui, |ui| dirty |= material_ui(ui, p));
                    }
                });
                self.materials_dirty |= dirty;
            });
        let changed = format!("{self:?}") != before;
        self.panel_right = shown.response.rect.max.x;
        changed
    }

    fn shading_ui(&mut self, ui: &mut egui::Ui) {
        egui::ComboBox::from_label("method")
            .selected_text(self.method.name())
            .show_ui(ui, |ui| {
                for m in Method::ALL {
                    ui.selectable_value(&mut self.method, *m, m.name())
                        .on_hover_text(m.summary());
                }
            });
        egui::ComboBox::from_label("quality")
            .selected_text(self.quality.name())
            .show_ui(ui, |ui| {
                for q in Quality::ALL {
                    ui.selectable_value(&mut self.quality, q, q.name());
                }
            });
        egui::ComboBox::from_label("debug view")
            .selected_text(DEBUG_VIEWS[self.debug_view as usize])
            .show_ui(ui, |ui| {
                for (i, v) in DEBUG_VIEWS.iter().enumerate() {
                    ui.selectable_value(&mut self.debug_view, i as u32, *v);
                }
            });
        ui.add(
            egui::Slider::new(&mut self.exposure, 0.05..=16.0)
                .logarithmic(true)
                .text("exposure"),
        );
    }

    fn animation_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = if self.paused { "play" } else { "pause" };
            if ui.button(label).clicked() {
                self.paused = !self.paused;
            }
            if ui.button("step").clicked() {
                self.paused = true;
                self.time += 1.0 / 60.0;
            }
            ui.add(egui::Slider::new(&mut self.speed, 0.0..=4.0).text("speed"));
        });
        let end = if self.duration > 0.0 {
            self.duration
        } else {
            10.0
        };
        ui.add(egui::Slider::new(&mut self.time, 0.0..=end).text("time (s)"));
    }
}

/// Widgets for one material; ranges are those of docs/material.md.
fn material_ui(ui: &mut egui::Ui, p: &mut MaterialParams) -> bool {
    let before = p.clone();
    ui.add(egui::Slider::new(&mut p.depth_scale, 0.0..=0.3).text("depth scale"));
    ui.add(egui::Slider::new(&mut p.n_min, 1..=256).text("samples min"));
    ui.add(egui::Slider::new(&mut p.n_max, 1..=256).text("samples max"));
    p.n_max = p.n_max.max(p.n_min);
    ui.add(egui::Slider::new(&mut p.lod_threshold, -4.0..=12.0).text("LOD threshold"));
    ui.add(egui::Slider::new(&mut p.lod_band, 0.0..=8.0).text("LOD band"));
    ui.checkbox(&mut p.shadows, "soft shadows");
    ui.add(egui::Slider::new(&mut p.shadow_softening, 0.01..=1.0).text("shadow softening"));
    ui.checkbox(&mut p.pixel_depth, "write displaced depth");
    ui.add(egui::Slider::new(&mut p.specular, 0.0..=4.0).text("specular"));
    ui.add(egui::Slider::new(&mut p.specular_power, 1.0..=256.0).text("specular power"));
    if p.validate().is_err() {
        *p = before.clone();
    }
    *p != before
}

/// GPU time per pass with a small history plot.
fn timings_ui(ui: &mut egui::Ui, t: &Timings, fps: f32) {
    let last = |q: &VecDeque<f32>| q.back().copied().unwrap_or(0.0);
    let update = match t.update.back() {
        Some(u) => format!(" · height update {u:.2} ms"),
        None => String::new(),
    };
    let shadow = match t.shadow.back() {
        Some(s) => format!(" · shadow maps {s:.2} ms"),
        None => String::new(),
    };
    ui.label(format!(
        "GPU scene {:.2} ms · UI {:.2} ms{update}{shadow} · {fps:.0} fps",
        last(&t.scene),
        last(&t.ui)
    ));
    let (rect, _) = ui.allocate_exact_size(egui::vec2(230.0, 60.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(24));
    let all = t
        .scene
        .iter()
        .chain(&t.ui)
        .chain(&t.update)
        .chain(&t.shadow);
    let max = all.fold(1e-3f32, |a, &b| a.max(b));
    for (q, color) in [
        (&t.scene, egui::Color32::from_rgb(240, 160, 60)),
        (&t.ui, egui::Color32::from_rgb(90, 170, 250)),
        (&t.update, egui::Color32::from_rgb(120, 220, 120)),
        (&t.shadow, egui::Color32::from_rgb(200, 120, 220)),
    ] {
        let points: Vec<egui::Pos2> = q
            .iter()
            .enumerate()
            .map(|(i, v)| {
                egui::pos2(
                    rect.left() + rect.width() * i as f32 / (HISTORY - 1) as f32,
                    rect.bottom() - rect.height() * (v / max).clamp(0.0, 1.0),
                )
            })
            .collect();
        painter.add(egui::Shape::line(points, egui::Stroke::new(1.0, color)));
    }
    ui.label(format!(
        "plot: last {HISTORY} frames (orange scene, blue UI, green height update, violet shadow maps), top = {max:.2} ms"
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        let m = MaterialParams::default();
        Params::new(
            Method::default_method(),
            Quality::High,
            vec![("a".into(), m.clone()), ("b".into(), m)],
            4.0,
        )
    }

    #[test]
    fn scripted_edits_are_panel_edits() {
        let mut p = params();
        p.set("depth_scale", "0.1").unwrap();
        assert!(p.take_dirty());
        assert!(p.materials.iter().all(|(_, m)| m.depth_scale == 0.1));
        p.set("b.shadows", "off").unwrap();
        assert!(p.materials[0].1.shadows && !p.materials[1].1.shadows);
        p.set("method", "pom").unwrap();
        assert_eq!(p.method.name(), "pom");
        p.set("debug_view", "steps").unwrap();
        assert_eq!(p.debug_view, 2);
        p.set("exposure", "2.5").unwrap();
        assert_eq!(p.exposure, 2.5);
    }

    #[test]
    fn bad_scripts_name_the_key() {
        let mut p = params();
        for (k, v) in [
            ("depth_scale", "nan"),
            ("depth_scale", "7"),
            ("c.depth_scale", "0.1"),
            ("colour", "red"),
            ("method", "magic"),
            ("debug_view", "9"),
            ("shadows", "maybe"),
            ("exposure", "0"),
            ("exposure", "100"),
        ] {
            let e = p.set(k, v).unwrap_err();
            assert!(e.contains(k), "{e}");
        }
        assert!(!p.take_dirty());
    }
}
