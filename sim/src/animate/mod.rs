//! Animated GIF (or one PNG frame) of a run, drawn from its `telemetry.csv` in the orbital
//! frame `O` of the system centre of mass (SPEC §2): the tug and the debris as boxes with
//! their body axes, the tether between the attachments, a zoom on the debris with its
//! anchor, the offset's travel and the anchor's recent path, the numbers of the row and
//! three time histories with a cursor.
//!
//! - [`scene`]: masses, anchors, offset plane and box sizes (`scene.json`, written by
//!   `tst-sim run`);
//! - [`track`]: the telemetry read back and turned into poses in `O`;
//! - [`view`]: the layout and the projections (exposed so that a test can compute where
//!   a point of `O` must land);
//! - `render`, `encode`: drawing with plotters, the GIF palette and encoder;
//! - `error`, `options`: [`AnimateError`] and [`Options`], re-exported here.
//!
//! Each child names the sibling it needs (`super::scene::Scene`), never this module, so
//! that the re-exports make no import cycle (`sim/tests/module_graph.rs`).
//!
//! No command-line or terminal code here: progress goes through a callback.

mod encode;
mod error;
mod options;
mod render;
pub mod scene;
pub mod track;
pub mod view;

use std::path::Path;

use plotters::prelude::*;

pub use error::AnimateError;
pub use options::Options;
pub use scene::{Scene, SCENE_FILE};
pub use track::{Snapshot, Track};
pub use view::{Camera, Layout, Projection, View};

/// File name of the telemetry in a run folder (SPEC §6).
pub const TELEMETRY_FILE: &str = "telemetry.csv";
/// The lumped tether's shape in a run folder (absent for a massless tether): the tether
/// is then drawn through its beads.
pub const TETHER_FILE: &str = "tether.csv";

/// Colours a test can look for: the tether, the tug's and the debris' attachment markers.
pub mod colours {
    /// [-] RGB of the taut tether
    pub const TETHER: [u8; 3] = super::render::TETHER;
    /// [-] RGB of the marker at the tug's attachment `P1`
    pub const TUG_ANCHOR: [u8; 3] = super::render::TUG_ANCHOR;
    /// [-] RGB of the marker at the debris' attachment `P2`
    pub const DEBRIS_ANCHOR: [u8; 3] = super::render::DEBRIS_ANCHOR;
}

/// What [`Animation::write_gif`] wrote.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GifStats {
    /// frames
    pub frames: u64,
    /// [B] file size
    pub bytes: u64,
    /// [s] time between frames as stored (GIF has 0.01 s steps)
    pub frame_delay_s: f64,
}

/// A run ready to be drawn.
#[derive(Debug, Clone)]
pub struct Animation {
    scene: Scene,
    track: Track,
    options: Options,
    view: View,
}

impl Animation {
    /// Read a run folder: `DIR/telemetry.csv` and `DIR/scene.json`, or `scene` when given
    /// (for a folder written before `scene.json` existed).
    pub fn load(dir: &Path, scene: Option<Scene>, options: Options) -> Result<Self, AnimateError> {
        options.check()?;
        let telemetry = dir.join(TELEMETRY_FILE);
        if !telemetry.is_file() {
            return Err(AnimateError::MissingTelemetry { path: telemetry });
        }
        let scene = match scene {
            Some(s) => s,
            None => Scene::read(&dir.join(SCENE_FILE))?,
        };
        let mut track = Track::read(&telemetry, &scene)?;
        let beads = dir.join(TETHER_FILE);
        if beads.is_file() {
            track.read_beads(&beads)?;
        }
        Ok(Self::new(scene, track, options))
    }

    /// From a scene and a track, with the default layout and camera.
    pub fn new(scene: Scene, track: Track, options: Options) -> Self {
        let view = View::fit(Layout::default(), Camera::default(), &track, &scene);
        Self {
            scene,
            track,
            options,
            view,
        }
    }

    /// The layout and projections.
    pub fn view(&self) -> &View {
        &self.view
    }

    /// The rows as drawn.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// [s] the times of the GIF's frames: from the first row every `speed / fps`
    /// simulated seconds to the last row; each frame shows the row nearest its time.
    pub fn frame_times_s(&self) -> Vec<f64> {
        let (t0, t1) = self.track.time_range_s();
        let dt = self.options.speed / self.options.fps;
        // the tolerance keeps the last row when the run length is a whole number of steps
        let n = ((t1 - t0) / dt + 1e-9).floor() as u64 + 1;
        (0..n).map(|k| t0 + k as f64 * dt).collect()
    }

    /// The row shown at `t_s`: the nearest one; an error outside the run.
    pub fn row_at(&self, t_s: f64) -> Result<usize, AnimateError> {
        let (t0, t1) = self.track.time_range_s();
        // half a microsecond of slack for times typed from the CSV's decimal form
        if !(t_s >= t0 - 5e-7 && t_s <= t1 + 5e-7) {
            return Err(AnimateError::TimeOutside {
                t_s,
                t0_s: t0,
                t1_s: t1,
            });
        }
        Ok(self.track.nearest(t_s))
    }

    fn ctx(&self) -> render::Ctx<'_> {
        render::Ctx {
            view: &self.view,
            scene: &self.scene,
            track: &self.track,
            options: &self.options,
        }
    }

    fn buffer_len(&self) -> usize {
        let l = &self.view.layout;
        l.width as usize * l.height as usize * 3
    }

    /// The frame at `t_s` as RGB bytes, `width × height × 3`, rows top to bottom.
    pub fn render_rgb(&self, t_s: f64) -> Result<Vec<u8>, AnimateError> {
        let i = self.row_at(t_s)?;
        crate::plots::register_fonts().map_err(|e| AnimateError::Draw(e.to_string()))?;
        let l = self.view.layout;
        let mut buf = vec![0u8; self.buffer_len()];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (l.width, l.height)).into_drawing_area();
            let ctx = self.ctx();
            let charts = render::draw_static(&root, &ctx)?;
            render::draw_frame(&root, &ctx, &charts, i)?;
            root.present()
                .map_err(|e| AnimateError::Draw(e.to_string()))?;
        }
        Ok(buf)
    }

    /// Write the frame at `t_s` as a PNG.
    pub fn write_png(&self, t_s: f64, path: &Path) -> Result<(), AnimateError> {
        let buf = self.render_rgb(t_s)?;
        let l = self.view.layout;
        let write_err = |reason: String| AnimateError::Write {
            path: path.to_path_buf(),
            reason,
        };
        let root = BitMapBackend::new(path, (l.width, l.height)).into_drawing_area();
        root.draw(
            &plotters::element::BitMapElement::with_owned_buffer((0, 0), (l.width, l.height), buf)
                .ok_or_else(|| write_err("frame buffer of the wrong size".into()))?,
        )
        .map_err(|e| write_err(e.to_string()))?;
        root.present().map_err(|e| write_err(e.to_string()))
    }

    /// Write the animated GIF; `progress(done, total)` after each frame.
    pub fn write_gif(
        &self,
        path: &Path,
        mut progress: impl FnMut(u64, u64),
    ) -> Result<GifStats, AnimateError> {
        crate::plots::register_fonts().map_err(|e| AnimateError::Draw(e.to_string()))?;
        let write_err = |reason: String| AnimateError::Write {
            path: path.to_path_buf(),
            reason,
        };
        let l = self.view.layout;
        let times = self.frame_times_s();
        let total = times.len() as u64;
        let ctx = self.ctx();
        // the parts that never change, drawn once
        let mut background = vec![0u8; self.buffer_len()];
        let charts = {
            let root = BitMapBackend::with_buffer(&mut background, (l.width, l.height))
                .into_drawing_area();
            let charts = render::draw_static(&root, &ctx)?;
            root.present()
                .map_err(|e| AnimateError::Draw(e.to_string()))?;
            charts
        };
        let file = std::fs::File::create(path).map_err(|e| write_err(e.to_string()))?;
        let palette = encode::Palette::new();
        let mut gif = encode::GifWriter::new(
            std::io::BufWriter::new(file),
            l.width as u16,
            l.height as u16,
            &palette,
            self.options.delay_cs(),
        )
        .map_err(|e| write_err(e.to_string()))?;
        let mut buf = background.clone();
        let mut idx = Vec::with_capacity(buf.len() / 3);
        for (k, &t) in times.iter().enumerate() {
            buf.copy_from_slice(&background);
            {
                let root =
                    BitMapBackend::with_buffer(&mut buf, (l.width, l.height)).into_drawing_area();
                render::draw_frame(&root, &ctx, &charts, self.track.nearest(t))?;
                root.present()
                    .map_err(|e| AnimateError::Draw(e.to_string()))?;
            }
            palette.indices(&buf, &mut idx);
            gif.frame(&idx).map_err(|e| write_err(e.to_string()))?;
            progress(k as u64 + 1, total);
        }
        let frames = gif.frames;
        let mut out = gif.finish().map_err(|e| write_err(e.to_string()))?;
        std::io::Write::flush(&mut out).map_err(|e| write_err(e.to_string()))?;
        drop(out);
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len());
        Ok(GifStats {
            frames,
            bytes,
            frame_delay_s: f64::from(self.options.delay_cs()) / 100.0,
        })
    }
}

/// The scene of a scenario file (for a run folder without `scene.json`).
pub fn scene_of_scenario_file(path: &Path) -> Result<Scene, AnimateError> {
    crate::scenario::Scenario::load(path)
        .map(|s| Scene::from_scenario(&s))
        .map_err(|e| AnimateError::BadScene {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}
