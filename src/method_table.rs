// The parallax methods, defined once.
//
// This file is `include!`d by `build.rs` (which compiles one shader variant
// per method, per output set) and by `src/options.rs` (which generates the
// `Method` enum and its properties). It defines `method_table!(callback)`,
// which calls the includer's macro `callback!` with one tuple per row,
//   (Variant, name, define, refine, steps, samples, depth, doc)
// so a method's name, shader define, refinement, sample rule and depth
// write exist only here. Row order is the enum's order and the `METHOD`
// value of the shader.
//
// Fields:
//   name     the CLI and file name (`--method`, bench CSV)
//   define   the shader's named define; `glsl/material.frag` compares
//            `METHOD` with these names, never with numbers
//   refine   how the bracket of the linear search is resolved
//            (`glsl/pom.glsl`): Chord (the paper), None (first sample
//            below), Binary (bisections), Illinois (chord + secant steps),
//            Exact (no linear search: the max-pyramid traversal and the
//            exact bilinear-patch solve), with the number of refinement
//            steps
//   samples  how a sample-count sweep maps onto the method's range
//            (`Method::samples_for`): Fixed (the method takes no count),
//            View (n by N·V, n_min = n_max / 6), Dxsdk (the sample's 8 of
//            50), Texels (budget by texel length, n_min = 2)
//   depth    whether the method can write the displaced depth (bump
//            mapping displaces nothing, so it never does)
macro_rules! method_table {
    ($callback:ident) => {
        method_rows! { $callback;
            /// Normal mapping only: no ray cast, no self-shadows.
            Bump {
                name: "bump",
                define: "METHOD_BUMP",
                refine: Chord(0),
                samples: Fixed,
                depth: false,
            },
            /// Parallax occlusion mapping as in the paper: n by N·V, the chord of
            /// the bracketing samples.
            Pom {
                name: "pom",
                define: "METHOD_POM",
                refine: Chord(0),
                samples: View,
                depth: true,
            },
            /// Parallax mapping with offset limiting (one height fetch).
            Parallax {
                name: "parallax",
                define: "METHOD_PARALLAX",
                refine: Chord(0),
                samples: Fixed,
                depth: true,
            },
            /// Steep parallax: linear search, the first sample below the surface.
            Steep {
                name: "steep",
                define: "METHOD_STEEP",
                refine: None(0),
                samples: View,
                depth: true,
            },
            /// Relief mapping: linear search, then bisection.
            Relief {
                name: "relief",
                define: "METHOD_RELIEF",
                refine: Binary(6),
                samples: View,
                depth: true,
            },
            /// A replica of the ATI/DX SDK sample: 8/50 samples by N·V, 7-tap
            /// shadows ignoring L.z, a one-level LOD blend with abrupt shadows.
            PomDxsdk {
                name: "pom-dxsdk",
                define: "METHOD_POM_DXSDK",
                refine: Chord(0),
                samples: Dxsdk,
                depth: true,
            },
            /// Steps budgeted by the ray's texel length at the LOD mip, heights
            /// fetched at the footprint's minor-axis mip, then Illinois secant
            /// refinement. The default: Pareto-best on every hard case
            /// (docs/speed-vs-error.md).
            PomSecant {
                name: "pom-secant",
                define: "METHOD_POM_SECANT",
                refine: Illinois(4),
                samples: Texels,
                depth: true,
            },
            /// Exact against the bilinear mip-0 field: a max-height pyramid
            /// traversal in texel space and the exact ray–bilinear-patch solve
            /// per cell; exact hard self-shadows by the same traversal.
            Exact {
                name: "exact",
                define: "METHOD_EXACT",
                refine: Exact(0),
                samples: Fixed,
                depth: true,
            },
            /// `exact` for the view ray, the soft shadow heuristic (as `pom`'s,
            /// on mip 0) instead of the exact hard one.
            ExactSoft {
                name: "exact-soft",
                define: "METHOD_EXACT_SOFT",
                refine: Exact(0),
                samples: Fixed,
                depth: true,
            },
        }
    };
}

/// Turns the named-field rows above into the tuples `method_table!` hands
/// to its callback (the doc comment joined into one string).
macro_rules! method_rows {
    ($callback:ident; $(
        $(#[doc = $doc:literal])*
        $variant:ident {
            name: $name:literal,
            define: $define:literal,
            refine: $refine:ident($steps:literal),
            samples: $samples:ident,
            depth: $depth:literal $(,)?
        }
    ),* $(,)?) => {
        $callback! { $(($variant, $name, $define, $refine, $steps, $samples, $depth, concat!($($doc),*)))* }
    };
}
