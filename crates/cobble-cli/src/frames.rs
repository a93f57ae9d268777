//! Which instants `render` draws and where each goes: one time
//! (`--time`), or a frame range (`--frames A..B --fps F`) whose output
//! paths carry the frame number in a run of `#`.
//!
//! Invariants: frame `k` is always drawn at time `k / fps` (computed in
//! f64, then rounded once to f32), so a frame rendered alone and the same
//! frame inside a range are the same instant; a range is inclusive, at
//! most [`MAX_FRAMES`] long, and its output pattern must hold a `#` run,
//! so no two frames write the same file.

use std::path::{Path, PathBuf};

/// The longest range one command renders.
pub const MAX_FRAMES: u64 = 1_000_000;

/// An inclusive range of frame numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub first: u64,
    pub last: u64,
}

/// Parses `A..B` (inclusive, A ≤ B) or a single frame `A`.
pub fn parse_range(s: &str) -> Result<FrameRange, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| format!("`{t}` is not a frame number (expected A..B, e.g. 0..47)"))
    };
    let (first, last) = match s.split_once("..") {
        Some((a, b)) => (num(a)?, num(b.strip_prefix('=').unwrap_or(b))?),
        None => {
            let a = num(s)?;
            (a, a)
        }
    };
    if last < first {
        return Err(format!(
            "the range {first}..{last} is empty (A must not exceed B)"
        ));
    }
    if last - first >= MAX_FRAMES {
        return Err(format!("at most {MAX_FRAMES} frames per command"));
    }
    Ok(FrameRange { first, last })
}

/// One frame to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Shot {
    /// Seconds into the animation.
    pub time: f32,
    pub out: PathBuf,
    pub aov: Option<PathBuf>,
}

/// The frames of one `render` command.
pub struct Shots {
    shots: Vec<(f32, Option<u64>)>,
    out: PathBuf,
    aov: Option<PathBuf>,
}

impl Shots {
    pub fn new(
        time: Option<f32>,
        frames: Option<FrameRange>,
        fps: f64,
        out: &Path,
        aov: Option<&Path>,
    ) -> Result<Shots, String> {
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(format!("--fps: must be in (0, 1000], got {fps}"));
        }
        let shots = match (time, frames) {
            (Some(_), Some(_)) => return Err("--time and --frames exclude each other".into()),
            (Some(t), None) => {
                if !(0.0..=1e6).contains(&t) {
                    return Err(format!(
                        "--time: must be a finite number of seconds in [0, 1e6], got {t}"
                    ));
                }
                vec![(t, None)]
            }
            (None, None) => vec![(0.0, None)],
            (None, Some(r)) => {
                for (flag, p) in [("--out", Some(out)), ("--aov", aov)] {
                    if let Some(p) = p {
                        if hash_run(p).is_none() {
                            return Err(format!(
                                "{flag}: {} has no `#` run for the frame number (e.g. frame_####.png)",
                                p.display()
                            ));
                        }
                    }
                }
                if r.last as f64 / fps > 1e6 {
                    return Err(format!(
                        "--frames: frame {} at {fps} fps is past 1e6 s",
                        r.last
                    ));
                }
                (r.first..=r.last)
                    .map(|k| (time_of(k, fps), Some(k)))
                    .collect()
            }
        };
        Ok(Shots {
            shots,
            out: out.to_path_buf(),
            aov: aov.map(Path::to_path_buf),
        })
    }

    pub fn iter(&self) -> impl Iterator<Item = Shot> + '_ {
        self.shots.iter().map(|&(time, k)| Shot {
            time,
            out: numbered(&self.out, k),
            aov: self.aov.as_deref().map(|a| numbered(a, k)),
        })
    }

    /// A progress bar for a range (none for one frame, or when stderr is
    /// not a terminal it draws nothing).
    pub fn progress(&self) -> Option<indicatif::ProgressBar> {
        (self.shots.len() > 1).then(|| {
            let bar = indicatif::ProgressBar::new(self.shots.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} frames, {elapsed} (eta {eta}) {wide_msg}",
                )
                .expect("static template"),
            );
            bar
        })
    }
}

/// The time of frame `k` at `fps` frames per second.
pub fn time_of(k: u64, fps: f64) -> f32 {
    (k as f64 / fps) as f32
}

/// The byte range of the last run of `#` in the file name.
fn hash_run(p: &Path) -> Option<(usize, usize)> {
    let name = p.file_name()?.to_str()?;
    let end = name.rfind('#')? + 1;
    let start = name[..end].trim_end_matches('#').len();
    Some((start, end))
}

/// `p` with its last `#` run replaced by frame `k`, zero-padded to the
/// run's width (unchanged without a frame number).
fn numbered(p: &Path, k: Option<u64>) -> PathBuf {
    let (Some(k), Some((a, b))) = (k, hash_run(p)) else {
        return p.to_path_buf();
    };
    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let file = format!("{}{k:0width$}{}", &name[..a], &name[b..], width = b - a);
    p.with_file_name(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("0..47"), Ok(FrameRange { first: 0, last: 47 }));
        assert_eq!(parse_range("5"), Ok(FrameRange { first: 5, last: 5 }));
        assert_eq!(parse_range("3..=4"), Ok(FrameRange { first: 3, last: 4 }));
        assert!(parse_range("4..3").is_err());
        assert!(parse_range("a..3").is_err());
        assert!(parse_range("-1..3").is_err());
    }

    #[test]
    fn numbering() {
        let p = Path::new("out/shot_####.png");
        assert_eq!(numbered(p, Some(7)), PathBuf::from("out/shot_0007.png"));
        assert_eq!(
            numbered(p, Some(123456)),
            PathBuf::from("out/shot_123456.png")
        );
        assert_eq!(numbered(p, None), p.to_path_buf());
        assert_eq!(hash_run(Path::new("a#b##.png")), Some((3, 5)));
        let r = Some(FrameRange { first: 0, last: 1 });
        assert!(Shots::new(None, r, 24.0, Path::new("x.png"), None).is_err());
        assert!(Shots::new(None, r, 0.0, Path::new("x#.png"), None).is_err());
        assert!(Shots::new(Some(f32::NAN), None, 24.0, Path::new("x.png"), None).is_err());
    }

    #[test]
    fn a_frame_alone_is_the_same_instant() {
        let fps = 30.0;
        let range = Shots::new(
            None,
            Some(FrameRange { first: 0, last: 99 }),
            fps,
            Path::new("f###.png"),
            None,
        )
        .unwrap();
        for (k, shot) in range.iter().enumerate() {
            let alone = Shots::new(
                None,
                Some(FrameRange {
                    first: k as u64,
                    last: k as u64,
                }),
                fps,
                Path::new("f###.png"),
                None,
            )
            .unwrap();
            assert_eq!(alone.iter().next().unwrap(), shot);
        }
    }
}
