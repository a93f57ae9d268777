//! The AOV contract (docs/material.md, "AOVs"): the per-pixel channels a
//! render writes beside its colour, their names and order, how the shader
//! packs them into RGBA32F attachments, and the float EXR file that holds
//! them. Everything that writes or reads AOVs goes through this module.
//!
//! Invariants: [`CHANNELS`] is the order the shader writes (channel `i` is
//! component `i % 4` of target `i / 4`, [`TARGETS`] targets, the last
//! component unused); an [`Aov`] built here has one plane of
//! `width × height` values per channel, in that order, row 0 at the top.
//! Reading never blocks on a non-regular file and refuses oversized EXR
//! headers before allocating (the limits of [`crate::images::exr_channels`]).

use std::path::{Path, PathBuf};

/// UV `u` where the view ray enters the reference plane (the mesh).
pub const ENTRY_U: &str = "entry.u";
/// UV `v` where the view ray enters the reference plane.
pub const ENTRY_V: &str = "entry.v";
/// `p.u`: the ray's UV offset per unit of depth `d` (the parallax offset
/// vector, `−depth_scale · V.xy / V.z`).
pub const PPD_U: &str = "ppd.u";
/// `p.v`: the ray's UV offset per unit of depth.
pub const PPD_V: &str = "ppd.v";
/// UV `u` of the method's hit, not wrapped.
pub const HIT_U: &str = "hit.u";
/// UV `v` of the method's hit, not wrapped.
pub const HIT_V: &str = "hit.v";
/// Depth of the hit in units of `d` (the faded depth inside the LOD band).
pub const HIT_DEPTH: &str = "hit.depth";
/// Light visibility from the hit (soft shadow), in [0, 1].
pub const VISIBILITY: &str = "visibility";
/// Level of detail of the height map, in mip levels.
pub const LOD: &str = "lod";
/// Height samples taken for the pixel.
pub const STEPS: &str = "steps";
/// 1 where a parallax material (`depth_scale > 0`) was shaded, else 0.
pub const COVERAGE: &str = "coverage";
/// Scene object index + 1; 0 where nothing was drawn (background).
pub const OBJECT: &str = "object";
/// Tangent-space direction toward the light, x (for the exact shadow).
pub const LIGHT_X: &str = "light.x";
/// Tangent-space direction toward the light, y.
pub const LIGHT_Y: &str = "light.y";
/// Tangent-space direction toward the light, z.
pub const LIGHT_Z: &str = "light.z";

/// Every AOV channel, in the order the shader writes them.
pub const CHANNELS: [&str; 15] = [
    ENTRY_U, ENTRY_V, PPD_U, PPD_V, HIT_U, HIT_V, HIT_DEPTH, VISIBILITY, LOD, STEPS, COVERAGE,
    OBJECT, LIGHT_X, LIGHT_Y, LIGHT_Z,
];

/// RGBA32F attachments holding [`CHANNELS`]: channel `i` is component
/// `i % 4` of target `i / 4`.
pub const TARGETS: usize = 4;

const _: () = assert!(CHANNELS.len() <= 4 * TARGETS && CHANNELS.len() > 4 * (TARGETS - 1));

/// Errors from packing, writing or reading AOVs; each names the file (where
/// there is one) and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum AovError {
    /// The OS error is printed in the message, not returned as a source
    /// (so chain-walking formats print it once).
    #[error("{path}: cannot read: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: {message}")]
    Exr { path: PathBuf, message: String },
    #[error("{path}: missing AOV channel `{channel}`")]
    MissingChannel {
        path: PathBuf,
        channel: &'static str,
    },
    #[error("{path}: AOV channel `{channel}` has {got} values, expected {expected}")]
    PlaneSize {
        path: PathBuf,
        channel: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{path}: cannot write: {message}")]
    Write { path: PathBuf, message: String },
    #[error("AOV targets: got {got}, expected {expected}")]
    TargetCount { got: usize, expected: usize },
    #[error("AOV target {index}: {got} floats, expected {expected} ({width}×{height} RGBA)")]
    TargetSize {
        index: usize,
        got: usize,
        expected: usize,
        width: u32,
        height: u32,
    },
    #[error("AOV image of {width}×{height} pixels is too large to address")]
    TooLarge { width: u32, height: u32 },
}

/// Per-pixel AOVs: one plane per channel of [`CHANNELS`], in that order,
/// each `width × height` values, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Aov {
    pub width: u32,
    pub height: u32,
    pub channels: Vec<Vec<f32>>,
}

impl Aov {
    /// The plane of a named channel (`None` for a name not in [`CHANNELS`]
    /// or a plane this value lacks).
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        CHANNELS
            .iter()
            .position(|c| *c == name)
            .and_then(|i| self.channels.get(i))
            .map(Vec::as_slice)
    }

    /// De-interleaves the [`TARGETS`] RGBA32F images the shader writes,
    /// each `width × height × 4` floats, row 0 at the top.
    pub fn from_targets(width: u32, height: u32, targets: &[&[f32]]) -> Result<Aov, AovError> {
        if targets.len() != TARGETS {
            return Err(AovError::TargetCount {
                got: targets.len(),
                expected: TARGETS,
            });
        }
        let n = pixels(width, height).ok_or(AovError::TooLarge { width, height })?;
        let expected = n
            .checked_mul(4)
            .ok_or(AovError::TooLarge { width, height })?;
        for (index, t) in targets.iter().enumerate() {
            if t.len() != expected {
                return Err(AovError::TargetSize {
                    index,
                    got: t.len(),
                    expected,
                    width,
                    height,
                });
            }
        }
        let channels = (0..CHANNELS.len())
            .map(|c| {
                targets[c / 4]
                    .iter()
                    .skip(c % 4)
                    .step_by(4)
                    .copied()
                    .collect()
            })
            .collect();
        Ok(Aov {
            width,
            height,
            channels,
        })
    }

    /// Writes a float EXR to `path` (no temporary file: the caller decides
    /// how to commit it): one layer named "aov", one f32 channel per
    /// channel of [`CHANNELS`], lossless.
    pub fn write_exr(&self, path: &Path) -> Result<(), AovError> {
        use exr::prelude::*;
        self.check_planes(path)?;
        let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = CHANNELS
            .iter()
            .zip(&self.channels)
            .map(|(name, plane)| AnyChannel::new(*name, FlatSamples::F32(plane.clone())))
            .collect();
        let layer = Layer::new(
            (self.width as usize, self.height as usize),
            LayerAttributes::named("aov"),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(channels),
        );
        Image::from_layer(layer)
            .write()
            .to_file(path)
            .map_err(|e| AovError::Write {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    }

    /// Reads an AOV EXR: the first layer, which must hold every channel of
    /// [`CHANNELS`] (others are ignored), each a full-size plane. Only a
    /// regular file is opened, and the EXR size limits apply.
    pub fn read_exr(path: &Path) -> Result<Aov, AovError> {
        let bytes = crate::file::read_regular(path).map_err(|error| AovError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let (w, h, mut list) =
            crate::images::exr_channels(&bytes).map_err(|message| AovError::Exr {
                path: path.to_path_buf(),
                message,
            })?;
        let exr_err = |message: String| AovError::Exr {
            path: path.to_path_buf(),
            message,
        };
        let (width, height) = match (u32::try_from(w), u32::try_from(h)) {
            (Ok(a), Ok(b)) if a > 0 && b > 0 => (a, b),
            _ => return Err(exr_err(format!("AOV image has size {w}×{h}"))),
        };
        let mut channels = Vec::with_capacity(CHANNELS.len());
        for channel in CHANNELS {
            let k = list.iter().position(|(n, _)| n == channel).ok_or_else(|| {
                AovError::MissingChannel {
                    path: path.to_path_buf(),
                    channel,
                }
            })?;
            channels.push(list.swap_remove(k).1);
        }
        let aov = Aov {
            width,
            height,
            channels,
        };
        aov.check_planes(path)?;
        Ok(aov)
    }

    /// Every channel present with `width × height` values.
    fn check_planes(&self, path: &Path) -> Result<(), AovError> {
        let expected = pixels(self.width, self.height).ok_or(AovError::TooLarge {
            width: self.width,
            height: self.height,
        })?;
        for (k, channel) in CHANNELS.iter().enumerate() {
            let plane = self.channels.get(k).ok_or(AovError::MissingChannel {
                path: path.to_path_buf(),
                channel,
            })?;
            if plane.len() != expected {
                return Err(AovError::PlaneSize {
                    path: path.to_path_buf(),
                    channel,
                    got: plane.len(),
                    expected,
                });
            }
        }
        Ok(())
    }
}

fn pixels(width: u32, height: u32) -> Option<usize> {
    (width as usize).checked_mul(height as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn dir(name: &str) -> PathBuf {
        crate::file::tests::temp_dir(&format!("aov-{name}"))
    }

    /// A 3×2 AOV whose every value tells its channel and pixel.
    fn sample() -> Aov {
        let (w, h) = (3u32, 2u32);
        Aov {
            width: w,
            height: h,
            channels: (0..CHANNELS.len())
                .map(|c| {
                    (0..w * h)
                        .map(|k| c as f32 * 100.0 + k as f32 + 0.25)
                        .collect()
                })
                .collect(),
        }
    }

    #[test]
    fn channel_names_are_the_shader_order() {
        assert_eq!(CHANNELS[0], "entry.u");
        assert_eq!(CHANNELS[10], "coverage");
        assert_eq!(CHANNELS[11], "object");
        assert_eq!(CHANNELS[14], "light.z");
        let a = sample();
        assert_eq!(a.channel(OBJECT).unwrap()[0], 1100.25);
        assert!(a.channel("nope").is_none());
    }

    #[test]
    fn exr_round_trip() {
        let p = dir("rt").join("aov.exr");
        let a = sample();
        a.write_exr(&p).unwrap();
        assert_eq!(Aov::read_exr(&p).unwrap(), a);
    }

    #[test]
    fn from_targets_unpacks_components() {
        let (w, h) = (2u32, 1u32);
        // Target t, pixel k, component c holds 1000t + 10k + c.
        let targets: Vec<Vec<f32>> = (0..TARGETS)
            .map(|t| {
                (0..w * h)
                    .flat_map(|k| (0..4).map(move |c| (1000 * t as u32 + 10 * k + c) as f32))
                    .collect()
            })
            .collect();
        let refs: Vec<&[f32]> = targets.iter().map(Vec::as_slice).collect();
        let a = Aov::from_targets(w, h, &refs).unwrap();
        assert_eq!(a.channels.len(), CHANNELS.len());
        assert_eq!(a.channel(ENTRY_U).unwrap(), &[0.0, 10.0]);
        assert_eq!(a.channel(HIT_DEPTH).unwrap(), &[1002.0, 1012.0]);
        assert_eq!(a.channel(COVERAGE).unwrap(), &[2002.0, 2012.0]);
        assert_eq!(a.channel(LIGHT_Z).unwrap(), &[3002.0, 3012.0]);
    }

    #[test]
    fn from_targets_checks_counts() {
        let t = vec![0.0f32; 2 * 2 * 4];
        let three = [t.as_slice(); 3];
        assert!(matches!(
            Aov::from_targets(2, 2, &three),
            Err(AovError::TargetCount { got: 3, .. })
        ));
        let short = vec![0.0f32; 15];
        let targets = [t.as_slice(), t.as_slice(), short.as_slice(), t.as_slice()];
        assert!(matches!(
            Aov::from_targets(2, 2, &targets),
            Err(AovError::TargetSize {
                index: 2,
                got: 15,
                expected: 16,
                ..
            })
        ));
    }

    #[test]
    fn missing_channel_is_named() {
        let p = dir("missing").join("aov.exr");
        sample().write_exr(&p).unwrap();
        // Rename `hit.v` to `hit.w` (the channel list stays sorted).
        let mut bytes = std::fs::read(&p).unwrap();
        let at = bytes
            .windows(6)
            .position(|w| w == b"hit.v\0")
            .expect("a hit.v channel");
        bytes[at + 4] = b'w';
        std::fs::write(&p, &bytes).unwrap();
        let e = Aov::read_exr(&p).unwrap_err();
        assert!(
            matches!(e, AovError::MissingChannel { channel: HIT_V, .. }),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.contains("hit.v") && msg.contains(&p.display().to_string()));
    }

    #[test]
    fn writing_a_short_plane_is_an_error() {
        let p = dir("short").join("aov.exr");
        let mut a = sample();
        a.channels[4].pop();
        assert!(matches!(
            a.write_exr(&p),
            Err(AovError::PlaneSize { channel: HIT_U, .. })
        ));
    }

    #[test]
    fn fifo_and_directory_are_refused_without_blocking() {
        let d = dir("fifo");
        let fifo = crate::file::tests::make_fifo(&d.join("aov.exr"));
        let start = Instant::now();
        let e = Aov::read_exr(&fifo).unwrap_err();
        assert!(start.elapsed() < Duration::from_secs(1));
        assert!(e.to_string().contains(&fifo.display().to_string()), "{e}");
        let e = Aov::read_exr(&d).unwrap_err();
        assert!(matches!(e, AovError::Io { .. }), "{e}");
        assert!(e.to_string().contains(&d.display().to_string()), "{e}");
    }

    /// An 8×8 file whose header claims a 100000×100000 data window is
    /// refused from the header, before any pixel storage is allocated.
    #[test]
    fn lying_header_is_refused() {
        let d = dir("lying");
        let p = d.join("aov.exr");
        let mut a = sample();
        a.width = 8;
        a.height = 8;
        for c in &mut a.channels {
            c.resize(64, 0.5);
        }
        a.write_exr(&p).unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        crate::images::tests::claim_size(&mut bytes, 100_000, 100_000);
        let lying = d.join("lying.exr");
        std::fs::write(&lying, &bytes).unwrap();
        let start = Instant::now();
        let e = Aov::read_exr(&lying).unwrap_err();
        assert!(start.elapsed() < Duration::from_secs(1));
        assert!(matches!(e, AovError::Exr { .. }), "{e}");
        assert!(e.to_string().contains("100000×100000"), "{e}");
    }
}
