//! Block compression of single- and two-channel maps on the CPU: BC4
//! (one channel, 8 bytes per 4×4 block) and BC5 (two BC4 blocks, red then
//! green), UNORM, as the Vulkan/Khronos data format specification lays
//! them out; their decoders (the CPU model the tests compare the GPU's
//! sampling with); and the box-filtered mip chain the compressed levels
//! are encoded from.
//!
//! Invariants: every encoder output decodes ([`bc4_decode`]) to values in
//! [0, 1]; a block whose texels take at most two values that are
//! multiples of 1/255 decodes to them exactly; the chain of
//! [`bc_levels`] stops before a level narrower than one block on either
//! side (those levels would each cost a whole block for fewer texels),
//! with at least one level.

/// Bytes of one BC4 block (BC5: twice this).
pub const BC4_BLOCK_BYTES: usize = 8;

/// Levels of a compressed chain for a `w × h` map: level l exists while
/// both `w >> l` and `h >> l` are at least 4; level 0 always.
pub fn bc_levels(w: u32, h: u32) -> u32 {
    let mut l = 1;
    while (w >> l) >= 4 && (h >> l) >= 4 {
        l += 1;
    }
    l
}

/// Blocks across and down a `w × h` level.
pub fn blocks(w: u32, h: u32) -> (usize, usize) {
    (w.div_ceil(4) as usize, h.div_ceil(4) as usize)
}

/// One channel of a map: `w × h` values in [0, 1], row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
}

impl Channel {
    /// The value at (x, y), clamped to the edge.
    fn at(&self, x: u32, y: u32) -> f32 {
        let x = x.min(self.width - 1);
        let y = y.min(self.height - 1);
        self.values[(y * self.width + x) as usize]
    }

    /// The next level: each texel the mean of its 2×2 parents (an odd
    /// side's last texel repeats its edge), sides halved and at least 1.
    pub fn half(&self) -> Channel {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let mut values = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (x0, y0) = (2 * x, 2 * y);
                let s = self.at(x0, y0)
                    + self.at(x0 + 1, y0)
                    + self.at(x0, y0 + 1)
                    + self.at(x0 + 1, y0 + 1);
                values.push(s * 0.25);
            }
        }
        Channel {
            width: w,
            height: h,
            values,
        }
    }

    /// Levels `0..levels` of this channel, level 0 itself.
    pub fn chain(self, levels: u32) -> Vec<Channel> {
        let mut out = vec![self];
        while out.len() < levels as usize {
            let next = out[out.len() - 1].half();
            out.push(next);
        }
        out
    }
}

/// The eight palette values of a BC4 block with endpoints `r0`, `r1`
/// (as the format defines them: six interpolants when `r0 > r1`, else
/// four and the constants 0 and 1).
pub fn bc4_palette(r0: u8, r1: u8) -> [f32; 8] {
    let (a, b) = (f32::from(r0) / 255.0, f32::from(r1) / 255.0);
    let mut p = [a, b, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    if r0 > r1 {
        for i in 1..7 {
            p[i + 1] = ((7 - i) as f32 * a + i as f32 * b) / 7.0;
        }
    } else {
        for i in 1..5 {
            p[i + 1] = ((5 - i) as f32 * a + i as f32 * b) / 5.0;
        }
        p[7] = 1.0;
    }
    p
}

/// The 16 values one BC4 block decodes to, row-major.
pub fn bc4_decode_block(block: &[u8]) -> [f32; 16] {
    let p = bc4_palette(block[0], block[1]);
    let mut bits = 0u64;
    for (i, b) in block[2..8].iter().enumerate() {
        bits |= u64::from(*b) << (8 * i);
    }
    std::array::from_fn(|t| p[((bits >> (3 * t)) & 7) as usize])
}

/// The nearest palette entry of each texel and the squared error.
fn assign(texels: &[f32; 16], p: &[f32; 8]) -> ([u8; 16], f32) {
    let mut idx = [0u8; 16];
    let mut err = 0.0;
    for (t, v) in texels.iter().enumerate() {
        let (mut best, mut best_e) = (0, f32::INFINITY);
        for (i, q) in p.iter().enumerate() {
            let e = (v - q) * (v - q);
            if e < best_e {
                best = i;
                best_e = e;
            }
        }
        idx[t] = best as u8;
        err += best_e;
    }
    (idx, err)
}

/// One BC4 block of `texels` (values in [0, 1]): the endpoint pair of
/// least squared error among those around the block's extremes (both
/// palette modes), the indices each texel's nearest entry.
pub fn bc4_encode_block(texels: &[f32; 16]) -> [u8; 8] {
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as i32;
    let lo = texels.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = texels.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let (qlo, qhi) = (q(lo), q(hi));
    // Values that are not extremes, for the six-value mode's range (its
    // palette has 0 and 1 as constants).
    let inner: Vec<f32> = texels
        .iter()
        .copied()
        .filter(|v| *v > 0.5 / 255.0 && *v < 254.5 / 255.0)
        .collect();
    let mut best = ([0u8; 16], f32::INFINITY, 0u8, 0u8);
    let mut try_pair = |r0: i32, r1: i32| {
        let (r0, r1) = (r0.clamp(0, 255) as u8, r1.clamp(0, 255) as u8);
        let (idx, e) = assign(texels, &bc4_palette(r0, r1));
        if e < best.1 {
            best = (idx, e, r0, r1);
        }
    };
    for d0 in -1..=1 {
        for d1 in -1..=1 {
            // Eight values: r0 > r1 (equal endpoints are the other mode,
            // which decodes them alike).
            try_pair(qhi + d0, qlo + d1);
        }
    }
    if !inner.is_empty() {
        let ilo = q(inner.iter().copied().fold(f32::INFINITY, f32::min));
        let ihi = q(inner.iter().copied().fold(f32::NEG_INFINITY, f32::max));
        for d0 in -1..=1 {
            for d1 in -1..=1 {
                // Six values: r0 <= r1.
                let (a, b) = (ilo + d0, ihi + d1);
                try_pair(a.min(b), a.max(b));
            }
        }
    }
    let (idx, _, r0, r1) = best;
    let mut bits = 0u64;
    for (t, i) in idx.iter().enumerate() {
        bits |= u64::from(*i) << (3 * t);
    }
    let mut out = [0u8; 8];
    out[0] = r0;
    out[1] = r1;
    out[2..8].copy_from_slice(&bits.to_le_bytes()[..6]);
    out
}

/// The 4×4 block at block (bx, by) of `c`, edge texels repeated past the
/// level's border.
fn block_texels(c: &Channel, bx: usize, by: usize) -> [f32; 16] {
    std::array::from_fn(|t| c.at((bx * 4 + t % 4) as u32, (by * 4 + t / 4) as u32))
}

/// `c` as BC4 blocks, row-major.
pub fn bc4_encode(c: &Channel) -> Vec<u8> {
    let (bw, bh) = blocks(c.width, c.height);
    let mut out = Vec::with_capacity(bw * bh * BC4_BLOCK_BYTES);
    for by in 0..bh {
        for bx in 0..bw {
            out.extend_from_slice(&bc4_encode_block(&block_texels(c, bx, by)));
        }
    }
    out
}

/// `r` and `g` (the same size) as BC5 blocks: per block, `r`'s BC4 block
/// then `g`'s.
pub fn bc5_encode(r: &Channel, g: &Channel) -> Vec<u8> {
    assert_eq!((r.width, r.height), (g.width, g.height));
    let (bw, bh) = blocks(r.width, r.height);
    let mut out = Vec::with_capacity(bw * bh * 2 * BC4_BLOCK_BYTES);
    for by in 0..bh {
        for bx in 0..bw {
            out.extend_from_slice(&bc4_encode_block(&block_texels(r, bx, by)));
            out.extend_from_slice(&bc4_encode_block(&block_texels(g, bx, by)));
        }
    }
    out
}

/// Decodes a `w × h` level of BC4 blocks (`stride` bytes per block, the
/// channel's block at `offset` within it: BC4 is (8, 0), BC5's red
/// (16, 0) and green (16, 8)).
pub fn bc4_decode(data: &[u8], w: u32, h: u32, stride: usize, offset: usize) -> Channel {
    let (bw, _) = blocks(w, h);
    let mut values = vec![0.0; (w * h) as usize];
    for y in 0..h as usize {
        for x in 0..w as usize {
            let b = (y / 4) * bw + x / 4;
            let at = b * stride + offset;
            let texels = bc4_decode_block(&data[at..at + BC4_BLOCK_BYTES]);
            values[y * w as usize + x] = texels[(y % 4) * 4 + x % 4];
        }
    }
    Channel {
        width: w,
        height: h,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> Channel {
        let values = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y));
        Channel {
            width: w,
            height: h,
            values: values.collect(),
        }
    }

    #[test]
    fn levels_stop_before_a_partial_block() {
        assert_eq!(bc_levels(512, 512), 8); // 512 .. 4
        assert_eq!(bc_levels(300, 200), 6); // 300×200 .. 9×6
        assert_eq!(bc_levels(1, 1), 1);
        assert_eq!(bc_levels(4, 64), 1);
    }

    #[test]
    fn two_valued_blocks_are_exact() {
        for (a, b) in [(0u8, 255u8), (17, 200), (90, 90), (255, 0), (3, 4)] {
            let t: [f32; 16] =
                std::array::from_fn(|i| f32::from(if i % 3 == 0 { a } else { b }) / 255.0);
            let d = bc4_decode_block(&bc4_encode_block(&t));
            assert_eq!(d, t, "endpoints {a}, {b}");
        }
    }

    #[test]
    fn smooth_ramps_stay_within_a_fourteenth_of_the_block_range() {
        // A ramp across each 4×4 block spans at most 3/63 of the range:
        // eight palette entries leave at most half a step plus rounding.
        let c = channel(64, 64, |x, y| (x + y) as f32 / 126.0);
        let enc = bc4_encode(&c);
        assert_eq!(enc.len(), 16 * 16 * 8);
        let d = bc4_decode(&enc, 64, 64, 8, 0);
        let worst = c
            .values
            .iter()
            .zip(&d.values)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(worst <= 6.0 / 126.0 / 14.0 + 1.0 / 255.0, "worst {worst}");
    }

    #[test]
    fn outliers_at_the_extremes_use_the_six_value_mode() {
        // Mid-grey detail with a black and a white texel: the six-value
        // palette keeps 0 and 1 exact and spends its steps on the rest.
        let t: [f32; 16] = std::array::from_fn(|i| match i {
            0 => 0.0,
            15 => 1.0,
            _ => 0.4 + 0.01 * i as f32,
        });
        let block = bc4_encode_block(&t);
        assert!(block[0] <= block[1], "six-value mode: r0 <= r1");
        let d = bc4_decode_block(&block);
        assert_eq!((d[0], d[15]), (0.0, 1.0));
        for i in 1..15 {
            assert!(
                (d[i] - t[i]).abs() < 0.02,
                "texel {i}: {} vs {}",
                d[i],
                t[i]
            );
        }
    }

    #[test]
    fn bc5_holds_two_channels_and_odd_sizes_repeat_their_edge() {
        let r = channel(6, 5, |x, _| x as f32 / 5.0);
        let g = channel(6, 5, |_, y| y as f32 / 4.0);
        let enc = bc5_encode(&r, &g);
        assert_eq!(enc.len(), 2 * 2 * 16);
        let (dr, dg) = (bc4_decode(&enc, 6, 5, 16, 0), bc4_decode(&enc, 6, 5, 16, 8));
        // A block spans at most 0.75 here: half a step of its seven is 0.054.
        for (a, b) in r
            .values
            .iter()
            .zip(&dr.values)
            .chain(g.values.iter().zip(&dg.values))
        {
            assert!((a - b).abs() < 0.06, "{a} vs {b}");
        }
    }

    #[test]
    fn halving_averages_and_keeps_the_mean() {
        let c = channel(5, 4, |x, y| (x * 7 + y * 3) as f32 / 40.0);
        let chain = c.clone().chain(3);
        assert_eq!(
            chain
                .iter()
                .map(|l| (l.width, l.height))
                .collect::<Vec<_>>(),
            vec![(5, 4), (2, 2), (1, 1)]
        );
        assert_eq!(
            chain[1].values[0],
            (c.at(0, 0) + c.at(1, 0) + c.at(0, 1) + c.at(1, 1)) / 4.0
        );
    }
}
