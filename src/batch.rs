//! Batching: the draws of one pass, built from what each object draws.
//!
//! Planning ([`crate::plan`]) hands every object's index ranges of the
//! pass to a [`Batcher`] as [`Run`]s (which pipeline, which material,
//! which mesh, which winding, which indices). [`Batcher::finish_pass`]
//! sorts them and makes every set of equal runs one instanced draw: the
//! instance list names the objects (their elements of the `objects`
//! storage buffer, `src/interface/table.rs`), so objects that share mesh,
//! material, pipeline and winding cost one draw whatever their number.
//!
//! Invariants:
//! - every run handed in is drawn exactly once, by exactly one instance
//!   of exactly one draw, with its own pipeline, material, mesh, winding
//!   and index range (the unit tests check it), so a picture only changes
//!   by the order in which equal-depth fragments of *different* objects
//!   meet (depth test `LESS`: the first drawn stays), never by what is
//!   drawn;
//! - within a draw, instances follow the objects' order; draws follow the
//!   order in which their first run was handed in, so where nothing is
//!   batched the draws are the runs in the order given (an object's runs
//!   of its first chunk's pipeline, then the others, objects in order:
//!   the order of drawing one object at a time);
//! - pure and allocation-free once its vectors have grown: sorting is in
//!   place (`sort_unstable`), nothing else grows them.

/// Which of a material's pipelines a draw binds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) enum Pipe {
    /// Colour pass, the frame's method.
    Color = 0,
    /// Colour pass, bump mapping (chunks beyond the LOD band).
    Bump = 1,
    /// Shadow-map caster, the frame's method.
    Caster = 2,
    /// Shadow-map caster, the flat polygon.
    FlatCaster = 3,
}

/// Pipelines per material, indexed by `Pipe as usize`.
pub(crate) const PIPES: usize = 4;

/// One object's contiguous index range drawn with one pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Run {
    /// The pipeline.
    pub pipe: Pipe,
    /// The material (index into the scene layout's materials).
    pub material: u32,
    /// The mesh (index into the prepared scene's distinct meshes).
    pub mesh: u32,
    /// Whether the object's transform mirrors (clockwise front faces).
    pub mirrored: bool,
    /// First index in the mesh's index buffer.
    pub first: u32,
    /// Number of indices.
    pub count: u32,
}

/// One instanced draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DrawItem {
    /// What every instance draws.
    pub run: Run,
    /// First entry of the instance list ([`Batcher::instances`]).
    pub first_instance: u32,
    /// Number of instances (objects).
    pub instances: u32,
    /// When its first run was handed in (the pass's draw order).
    order: u32,
}

/// Collects the runs of a frame's passes and turns them into draws.
#[derive(Default)]
pub(crate) struct Batcher {
    /// The current pass's runs with their object and the order they came
    /// in (scratch).
    pending: Vec<(Run, u32, u32)>,
    /// Every pass's draws, pass after pass.
    draws: Vec<DrawItem>,
    /// Where each finished pass's draws end in `draws`.
    pass_ends: Vec<usize>,
    /// The objects each draw's instances draw, in draw order.
    instances: Vec<u32>,
}

impl Batcher {
    /// Empties it for a new frame (keeping the capacity).
    pub fn clear(&mut self) {
        self.pending.clear();
        self.draws.clear();
        self.pass_ends.clear();
        self.instances.clear();
    }

    /// Makes room for `passes` passes of at most `runs` runs each, so a
    /// frame that hands in more runs than the last does not grow a vector
    /// (a no-op once they are that large).
    pub fn reserve(&mut self, runs: usize, passes: usize) {
        let grow = |len: usize, want: usize| want.saturating_sub(len);
        self.pending.reserve(grow(self.pending.len(), runs));
        self.draws.reserve(grow(self.draws.len(), runs * passes));
        self.instances
            .reserve(grow(self.instances.len(), runs * passes));
        self.pass_ends.reserve(grow(self.pass_ends.len(), passes));
    }

    /// Adds `object`'s `run` to the current pass.
    pub fn push(&mut self, object: u32, run: Run) {
        let order = self.pending.len() as u32;
        self.pending.push((run, object, order));
    }

    /// Adds `object`'s runs of `chunks` (index ranges in index-buffer
    /// order) for which `pipe(k)` is `Some`: the runs of the first chunk's
    /// pipeline, then the others'; contiguous ranges with the same
    /// pipeline are one run. `template` gives material, mesh and winding.
    pub fn push_chunks(
        &mut self,
        object: u32,
        template: Run,
        chunks: impl Iterator<Item = (u32, u32)> + Clone,
        pipe: impl Fn(usize) -> Option<Pipe>,
    ) {
        let Some(lead) = chunks.clone().enumerate().find_map(|(k, _)| pipe(k)) else {
            return;
        };
        for first_class in [true, false] {
            let mut open: Option<Run> = None;
            for (k, (first, count)) in chunks.clone().enumerate() {
                let p = pipe(k).filter(|p| (*p == lead) == first_class);
                match (open.as_mut(), p) {
                    (Some(r), Some(p)) if r.pipe == p && r.first + r.count == first => {
                        r.count += count;
                        continue;
                    }
                    _ => {}
                }
                if let Some(r) = open.take() {
                    self.push(object, r);
                }
                open = p.map(|pipe| Run {
                    pipe,
                    first,
                    count,
                    ..template
                });
            }
            if let Some(r) = open {
                self.push(object, r);
            }
        }
    }

    /// Ends the current pass: equal runs become one draw whose instances
    /// are their objects.
    pub fn finish_pass(&mut self) {
        // Equal runs together, by object (and so by order: objects are
        // handed in in order).
        self.pending.sort_unstable();
        let start = self.draws.len();
        let mut i = 0;
        while i < self.pending.len() {
            let (run, _, order) = self.pending[i];
            let first_instance = self.instances.len() as u32;
            let mut j = i;
            while j < self.pending.len() && self.pending[j].0 == run {
                self.instances.push(self.pending[j].1);
                j += 1;
            }
            self.draws.push(DrawItem {
                run,
                first_instance,
                instances: (j - i) as u32,
                order,
            });
            i = j;
        }
        self.draws[start..].sort_unstable_by_key(|d| d.order);
        self.pending.clear();
        self.pass_ends.push(self.draws.len());
    }

    /// The draws of finished pass `pass` (0 first); empty past the last.
    pub fn pass(&self, pass: usize) -> &[DrawItem] {
        let start = if pass == 0 {
            0
        } else {
            self.pass_ends
                .get(pass - 1)
                .copied()
                .unwrap_or(self.draws.len())
        };
        let end = self.pass_ends.get(pass).copied().unwrap_or(start);
        &self.draws[start..end]
    }

    /// Every finished pass's draws.
    pub fn draws(&self) -> &[DrawItem] {
        &self.draws
    }

    /// The instance list: entry `first_instance + i` of a draw is the
    /// object its instance `i` draws.
    pub fn instances(&self) -> &[u32] {
        &self.instances
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(pipe: Pipe, material: u32, mesh: u32, first: u32, count: u32) -> Run {
        Run {
            pipe,
            material,
            mesh,
            mirrored: false,
            first,
            count,
        }
    }

    /// Every run handed in is drawn once, by one instance of a draw with
    /// its own pipeline, material, mesh, winding and indices; equal runs
    /// share a draw; passes stay apart.
    #[test]
    fn every_run_is_drawn_once() {
        let mut b = Batcher::default();
        let mut handed: Vec<Vec<(Run, u32)>> = vec![Vec::new(), Vec::new()];
        let mut firsts: Vec<Vec<Run>> = vec![Vec::new(), Vec::new()];
        for pass in 0..2 {
            for object in 0..50u32 {
                let r = run(
                    if object % 3 == 0 {
                        Pipe::Color
                    } else {
                        Pipe::Bump
                    },
                    object % 2,
                    object % 4 / 2,
                    0,
                    96,
                );
                let r = Run {
                    mirrored: object % 7 == 0,
                    ..r
                };
                let extra = run(Pipe::Color, object % 2, 0, 96 + pass as u32, 6);
                let runs = if object % 5 == 0 {
                    vec![r, extra]
                } else {
                    vec![r]
                };
                for r in runs {
                    b.push(object, r);
                    handed[pass].push((r, object));
                    if !firsts[pass].contains(&r) {
                        firsts[pass].push(r);
                    }
                }
            }
            b.finish_pass();
        }
        for (pass, runs) in handed.iter().enumerate() {
            let mut drawn: Vec<(Run, u32)> = Vec::new();
            for d in b.pass(pass) {
                let objects = &b.instances()[d.first_instance as usize..][..d.instances as usize];
                assert!(
                    objects.windows(2).all(|w| w[0] < w[1]),
                    "instances in order"
                );
                drawn.extend(objects.iter().map(|o| (d.run, *o)));
            }
            let mut want = runs.clone();
            want.sort();
            drawn.sort();
            assert_eq!(drawn, want, "pass {pass}");
            // One draw per distinct run, in the order each first came.
            let order: Vec<Run> = b.pass(pass).iter().map(|d| d.run).collect();
            assert_eq!(order, firsts[pass], "pass {pass}: draw order");
        }
        assert!(b.pass(2).is_empty());
        assert_eq!(b.draws().len(), b.pass(0).len() + b.pass(1).len());
    }

    /// Contiguous chunks of one pipeline merge into one run; a skipped
    /// chunk or a change of pipeline starts another; the first chunk's
    /// pipeline comes first.
    #[test]
    fn chunks_merge_into_runs() {
        let mut b = Batcher::default();
        let chunks = [(0, 6), (6, 6), (12, 6), (18, 6), (24, 6), (36, 6), (42, 6)];
        let classes = [
            Some(Pipe::Bump),
            Some(Pipe::Color),
            None,
            Some(Pipe::Color),
            Some(Pipe::Color),
            Some(Pipe::Bump),
            Some(Pipe::Bump),
        ];
        let template = run(Pipe::Color, 0, 0, 0, 0);
        b.push_chunks(3, template, chunks.iter().copied(), |k| classes[k]);
        b.finish_pass();
        let got: Vec<(Pipe, u32, u32)> = b
            .pass(0)
            .iter()
            .map(|d| (d.run.pipe, d.run.first, d.run.count))
            .collect();
        assert_eq!(
            got,
            vec![
                (Pipe::Bump, 0, 6),
                (Pipe::Bump, 36, 12),
                (Pipe::Color, 6, 6),
                (Pipe::Color, 18, 12)
            ]
        );
        assert!(b.instances().iter().all(|o| *o == 3));
    }

    /// A second frame reuses the vectors.
    #[test]
    fn reuse_keeps_capacity() {
        let mut b = Batcher::default();
        let fill = |b: &mut Batcher| {
            b.clear();
            for o in 0..100 {
                b.push(o, run(Pipe::Bump, o % 3, 0, 0, 36));
            }
            b.finish_pass();
        };
        fill(&mut b);
        let caps = (
            b.pending.capacity(),
            b.draws.capacity(),
            b.instances.capacity(),
        );
        fill(&mut b);
        assert_eq!(
            caps,
            (
                b.pending.capacity(),
                b.draws.capacity(),
                b.instances.capacity()
            )
        );
        assert_eq!(b.pass(0).len(), 3);
    }
}
