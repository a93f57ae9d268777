//! CPU view rays in f64, independent of the renderer: the pixel-centre ray
//! of a perspective camera (Vulkan conventions: row 0 at the top, the
//! vertical field of view, right-handed look-at), its nearest hit on the
//! front-facing world-space triangles of a scene, and the AOVs the
//! documented conventions (docs/material.md, "Conventions") predict there:
//! the entry UV and the parallax offset vector `p = −depth_scale · V.xy / V.z`
//! in the per-pixel tangent frame.
//!
//! The frame follows the documentation, not the shader's code: the
//! interpolated normal (object normal through the inverse-transpose of the
//! model matrix) and tangent (through the model matrix), Gram–Schmidt, and
//! the bitangent `B = ±N × T` oriented along `∂P/∂v` of the world-space
//! triangle (the documented `B = ∂P/∂v`), so the handedness is derived from
//! the geometry and the UVs alone, never from `tangent.w` or the sign of
//! the determinant.

use cobble::scene::{Camera, Scene};
use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};

/// A camera as geometry: eye, orthonormal basis and the image plane's
/// window (view slopes x/z, y/z at the image's left/bottom and right/top
/// edges, y up; symmetric for a scene camera, shifted for an off-axis one).
pub struct Cam {
    pub eye: DVec3,
    right: DVec3,
    up: DVec3,
    fwd: DVec3,
    lo: DVec2,
    hi: DVec2,
    pub width: u32,
    pub height: u32,
}

impl Cam {
    pub fn new(c: &Camera, width: u32, height: u32) -> Cam {
        let t = (f64::from(c.fov_y_deg).to_radians() * 0.5).tan();
        let a = f64::from(width) / f64::from(height);
        Cam::with_window(
            c,
            DVec2::new(-t * a, -t),
            DVec2::new(t * a, t),
            width,
            height,
        )
    }

    /// The camera at `c`'s position and orientation whose image spans the
    /// view slopes `lo..hi` (an off-axis window).
    pub fn with_window(c: &Camera, lo: DVec2, hi: DVec2, width: u32, height: u32) -> Cam {
        let eye = c.position.as_dvec3();
        let fwd = (c.target.as_dvec3() - eye).normalize();
        let right = fwd.cross(c.up.as_dvec3()).normalize();
        Cam {
            eye,
            right,
            up: right.cross(fwd),
            fwd,
            lo,
            hi,
            width,
            height,
        }
    }

    /// The unit direction through the framebuffer point (x, y) in pixels
    /// (pixel i's centre is x = i + 0.5; y grows downward).
    pub fn ray(&self, x: f64, y: f64) -> DVec3 {
        let sx = self.lo.x + x / f64::from(self.width) * (self.hi.x - self.lo.x);
        let sy = self.hi.y - y / f64::from(self.height) * (self.hi.y - self.lo.y);
        (self.fwd + self.right * sx + self.up * sy).normalize()
    }

    /// The framebuffer point of world point `p` (None behind the eye).
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        let q = p - self.eye;
        let z = q.dot(self.fwd);
        if z <= 1e-9 {
            return None;
        }
        let (sx, sy) = (q.dot(self.right) / z, q.dot(self.up) / z);
        Some(DVec2::new(
            (sx - self.lo.x) / (self.hi.x - self.lo.x) * f64::from(self.width),
            (self.hi.y - sy) / (self.hi.y - self.lo.y) * f64::from(self.height),
        ))
    }
}

/// One triangle of an object in world space, with its vertex attributes
/// already transformed (normals by the inverse-transpose, tangents by the
/// model matrix).
pub struct Tri {
    pub object: usize,
    /// Mesh vertex indices (triangles sharing one share attributes there).
    pub idx: [u32; 3],
    pub p: [DVec3; 3],
    pub uv: [DVec2; 3],
    pub n: [DVec3; 3],
    pub t: [DVec3; 3],
    /// The mesh's bitangent sign times the model's determinant sign (what
    /// the vertex stage passes on), kept only to report disagreements.
    pub tw: [f64; 3],
    /// Outward geometric normal in world space (object winding normal
    /// through the inverse-transpose).
    pub g: DVec3,
    /// `∂P/∂v` of the triangle in world space (zero for degenerate UVs).
    pub dpdv: DVec3,
}

/// Every triangle of every object of `scene`, in world space.
pub fn world_triangles(scene: &Scene) -> Vec<Tri> {
    let mut out = Vec::new();
    for (o, obj) in scene.objects.iter().enumerate() {
        let m: DMat4 = obj.transform.as_dmat4();
        let m3 = DMat3::from_mat4(m);
        let nm = m3.inverse().transpose();
        let det_sign = m3.determinant().signum();
        let mesh = &obj.mesh;
        for tri in mesh.indices.chunks_exact(3) {
            let idx = [tri[0], tri[1], tri[2]];
            let v = idx.map(|i| mesh.vertices[i as usize]);
            let po = v.map(|v| DVec3::from(v.position.map(f64::from)));
            let p = po.map(|q| m.transform_point3(q));
            let uv = v.map(|v| DVec2::from(v.uv.map(f64::from)));
            let n = v.map(|v| nm * DVec3::from(v.normal.map(f64::from)));
            let t = v.map(|v| {
                let t = DVec4::from(v.tangent.map(f64::from));
                m3 * t.truncate()
            });
            let tw = v.map(|v| f64::from(v.tangent[3]) * det_sign);
            let g = nm * (po[1] - po[0]).cross(po[2] - po[0]);
            // ∂P/∂v from the two edges and their UV differences.
            let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
            let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
            let det = d1.x * d2.y - d1.y * d2.x;
            let dpdv = if det.abs() > 1e-12 {
                (e2 * d1.x - e1 * d2.x) / det
            } else {
                DVec3::ZERO
            };
            out.push(Tri {
                object: o,
                idx,
                p,
                uv,
                n,
                t,
                tw,
                g,
                dpdv,
            });
        }
    }
    out
}

/// The nearest front-facing hit of a ray.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub tri: usize,
    pub t: f64,
    pub bary: [f64; 3],
}

/// Möller–Trumbore in f64: the ray parameter and barycentrics, if the ray
/// from `o` along `d` crosses the triangle in front of `o`.
fn intersect(o: DVec3, d: DVec3, p: &[DVec3; 3]) -> Option<(f64, [f64; 3])> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let q = d.cross(e2);
    let a = e1.dot(q);
    if a.abs() < 1e-300 {
        return None;
    }
    let s = (o - p[0]) / a;
    let b1 = s.dot(q);
    let r = s.cross(e1);
    let b2 = d.dot(r);
    let t = e2.dot(r);
    if b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || t <= 0.0 {
        return None;
    }
    Some((t, [1.0 - b1 - b2, b1, b2]))
}

/// Nearest hits for the framebuffer points `offset` away from every pixel
/// centre, row-major (back faces culled as the renderer culls them: a
/// triangle faces the eye when its outward normal does).
pub fn cast(cam: &Cam, tris: &[Tri], offset: DVec2) -> Vec<Option<Hit>> {
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut hits: Vec<Option<Hit>> = vec![None; w * h];
    for (k, tri) in tris.iter().enumerate() {
        if tri.g.dot(cam.eye - tri.p[0]) <= 0.0 {
            continue;
        }
        // Pixels whose ray can hit it: the projected bounding box (all of
        // the image if a vertex is behind the eye).
        let proj: Option<Vec<DVec2>> = tri.p.iter().map(|&p| cam.project(p)).collect();
        let (x0, x1, y0, y1) = match proj {
            Some(q) => {
                let lo = q.iter().fold(DVec2::splat(f64::MAX), |a, b| a.min(*b)) - offset - 1.0;
                let hi = q.iter().fold(DVec2::splat(f64::MIN), |a, b| a.max(*b)) - offset + 1.0;
                (
                    lo.x.max(0.0) as usize,
                    (hi.x.max(0.0) as usize).min(w),
                    lo.y.max(0.0) as usize,
                    (hi.y.max(0.0) as usize).min(h),
                )
            }
            None => (0, w, 0, h),
        };
        for y in y0..y1 {
            for x in x0..x1 {
                let d = cam.ray(x as f64 + 0.5 + offset.x, y as f64 + 0.5 + offset.y);
                if let Some((t, bary)) = intersect(cam.eye, d, &tri.p) {
                    let slot = &mut hits[y * w + x];
                    if !matches!(slot, Some(s) if s.t <= t) {
                        *slot = Some(Hit { tri: k, t, bary });
                    }
                }
            }
        }
    }
    hits
}

/// What the documented conventions predict at a hit.
#[derive(Clone, Copy, Debug)]
pub struct Expected {
    pub entry: DVec2,
    pub ppd: DVec2,
    /// V.z, the cosine of the view angle to the per-pixel normal.
    pub vz: f64,
    /// The world point hit.
    pub point: DVec3,
    /// The handedness the geometry gives (sign of B against N × T).
    pub sign: f64,
}

/// The entry UV and parallax offset vector at `hit` for a material of
/// `depth_scale` (None where the frame is undefined: degenerate normal,
/// tangent or UVs).
pub fn expected(cam: &Cam, tris: &[Tri], hit: &Hit, depth_scale: f64) -> Option<Expected> {
    let tri = &tris[hit.tri];
    let b = hit.bary;
    let lerp3 = |a: &[DVec3; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let entry = tri.uv[0] * b[0] + tri.uv[1] * b[1] + tri.uv[2] * b[2];
    let n = lerp3(&tri.n).try_normalize()?;
    let t_raw = lerp3(&tri.t);
    let t = (t_raw - n * n.dot(t_raw)).try_normalize()?;
    let nxt = n.cross(t);
    let along_v = nxt.dot(tri.dpdv);
    if tri.dpdv == DVec3::ZERO || along_v.abs() < 1e-9 * tri.dpdv.length() {
        return None;
    }
    let sign = along_v.signum();
    let bt = nxt * sign;
    let point = lerp3(&tri.p);
    let v = (cam.eye - point).normalize();
    let vts = DVec3::new(t.dot(v), bt.dot(v), n.dot(v));
    Some(Expected {
        entry,
        ppd: -depth_scale * DVec2::new(vts.x, vts.y) / vts.z,
        vz: vts.z,
        point,
        sign,
    })
}

/// The framebuffer point of world point `p` through a world-to-clip
/// matrix (Vulkan: y down), evaluated in f64: a check that [`Cam`] is the
/// camera the renderer uses.
pub fn project_clip(view_proj: DMat4, width: u32, height: u32, p: DVec3) -> DVec2 {
    let clip = view_proj * p.extend(1.0);
    DVec2::new(
        (clip.x / clip.w + 1.0) * 0.5 * f64::from(width),
        (clip.y / clip.w + 1.0) * 0.5 * f64::from(height),
    )
}
