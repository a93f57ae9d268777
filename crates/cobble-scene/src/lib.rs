//! `cobble-scene`: plain CPU data for what cobble renders (cameras,
//! lights (directional, point, spot), shadow settings, meshes with MikkTSpace tangents, height/normal/albedo
//! images and material parameters), the loaders that produce it (TOML
//! scenes, OBJ/MTL, glTF 2.0), and the
//! AOV contract ([`aov`]: channel names, GPU packing, EXR files). It never
//! depends on `ash`.

pub mod anim;
pub mod aov;
pub mod bc;
mod def;
pub mod dynamic;
pub mod error;
mod file;
pub mod gltf;
pub mod images;
pub mod limits;
pub mod load;
mod locate;
pub mod material;
pub mod mesh;
mod obj;
pub mod photometric;
pub mod scene;
pub mod skin;
pub mod texfile;
mod tracks;
mod validate;
mod vector;

pub use self::gltf::load_gltf_scene;
pub use aov::Aov;
pub use dynamic::DynamicHeight;
pub use error::{ErrorKind, SceneError};
pub use images::{HeightData, HeightMap, Rgba8Image};
pub use limits::MAX_LIGHTS;
pub use load::{load_scene, parse_scene};
pub use material::{
    Addressing, BlockLevels, Brdf, Compression, FileBlocks, Filter, HeightConvention, ImageSlot,
    ImageSource, ImageSources, Material, MaterialParams, NormalConvention, UvAffine, UvMaps, Wrap,
};
pub use mesh::{Lod, Mesh, Shape, Vertex};
pub use scene::{Camera, Light, LightKind, Object, Scene, ShadowSettings};
