//! glTF 2.0 binary (.glb): the cloth as one mesh with one morph target per
//! recorded frame and a STEP-interpolated `weights` animation that switches
//! target k on at frame k's time (Blender imports it as shape keys driven by
//! an action); every collider as a mesh on a node with LINEAR translation and
//! rotation channels (glTF's rotation LINEAR is the slerp the simulation
//! uses).
//!
//! Why morph targets: one object whose vertices move, as animators expect,
//! where a node per frame would give Blender thousands of objects. The weights'
//! keyframes form an N x N matrix that is one-hot per row: it is stored as a
//! sparse accessor (N indices and N ones over implicit zeros), so the file
//! grows linearly with N.
//!
//! Streaming: the binary chunk's vertex data goes to a spool (a temporary
//! file) as frames come, each collider's poses to spools of their own, and
//! `finish` writes the GLB header, the JSON chunk and then the binary chunk by
//! copying the spools. What stays in memory per frame is the frame's JSON
//! records (two accessors and a morph target, a few hundred bytes).

use std::collections::BTreeMap;
use std::io::{self, Write};

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use json::{accessor, animation, buffer, mesh, Index};
use serde_json::json as value;
use tela::Pose;

use crate::meshes::{collider_mesh, TriMesh};
use crate::spool::Spool;
use crate::take::Take;

const BIG: usize = 1 << 16;
const SMALL: usize = 1 << 12;
const VEC3_BYTES: u64 = 12;

/// GLB lengths are u32.
pub(crate) const MAX_GLB_BYTES: u64 = u32::MAX as u64;
/// The weights accessor has N x N elements indexed by u32.
pub(crate) const MAX_GLTF_FRAMES: u64 = 65_535;

struct Track {
    translation: Spool,
    rotation: Spool,
    node: Index<json::Node>,
    first: Option<Pose>,
    moved: bool,
}

/// The cloth's positions and normals at the first recorded frame, in f32.
type Base = (Vec<[f32; 3]>, Vec<[f32; 3]>);

/// A .glb being recorded.
pub(crate) struct GltfWriter {
    take: Take,
    root: json::Root,
    /// The binary chunk's first part: indices, collider meshes, then the
    /// cloth's vertex data (base, then every frame's displacements).
    bin: Spool,
    times: Spool,
    tracks: Vec<Track>,
    cloth_mesh: Index<json::Mesh>,
    cloth_node: Index<json::Node>,
    /// The cloth's vertex data view (created at the first frame).
    vertex_view: Option<Index<buffer::View>>,
    /// The first frame's positions and normals in f32: the base the morph targets displace.
    base: Option<Base>,
    frames: Vec<u64>,
}

impl GltfWriter {
    pub(crate) fn new(take: Take, dir: &std::path::Path) -> io::Result<GltfWriter> {
        let mut root = json::Root {
            asset: json::Asset {
                generator: Some(format!("tela-export {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".into(),
                ..Default::default()
            },
            ..Default::default()
        };
        let cloth_material = root.push(material("cloth", [0.80, 0.35, 0.25, 1.0], 0.8));
        let collider_material = root.push(material("collider", [0.60, 0.62, 0.66, 1.0], 0.6));
        let mut bin = Spool::new(dir, BIG)?;

        let indices: Vec<u32> = take.triangles.iter().flatten().copied().collect();
        let cloth_indices = push_indices(&mut root, &mut bin, &indices)?;
        let cloth_mesh = root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some("cloth".into()),
            primitives: vec![mesh::Primitive {
                attributes: BTreeMap::new(),
                extensions: None,
                extras: None,
                indices: Some(cloth_indices),
                material: Some(cloth_material),
                mode: Valid(mesh::Mode::Triangles),
                targets: Some(Vec::new()),
            }],
            weights: None,
        });
        let cloth_node =
            root.push(json::Node { name: Some("cloth".into()), mesh: Some(cloth_mesh), ..Default::default() });
        let mut nodes = vec![cloth_node];

        let mut tracks = Vec::new();
        for c in &take.colliders {
            let m = collider_mesh(c);
            let prim = push_trimesh(&mut root, &mut bin, &m, collider_material)?;
            let mesh = root.push(json::Mesh {
                extensions: None,
                extras: None,
                name: Some(c.prim.clone()),
                primitives: vec![prim],
                weights: None,
            });
            let node = root.push(json::Node { name: Some(c.prim.clone()), mesh: Some(mesh), ..Default::default() });
            nodes.push(node);
            tracks.push(Track {
                translation: Spool::new(dir, SMALL)?,
                rotation: Spool::new(dir, SMALL)?,
                node,
                first: None,
                moved: false,
            });
        }
        root.push(json::Scene { extensions: None, extras: None, name: Some(take.scene.clone()), nodes });
        root.scene = Some(Index::new(0));
        Ok(GltfWriter {
            take,
            root,
            bin,
            times: Spool::new(dir, SMALL)?,
            tracks,
            cloth_mesh,
            cloth_node,
            vertex_view: None,
            base: None,
            frames: Vec::new(),
        })
    }

    /// Frames recorded so far.
    pub(crate) fn frames(&self) -> u64 {
        self.frames.len() as u64
    }

    /// Bytes the GLB would have now, without the JSON.
    pub(crate) fn bin_bytes(&self) -> u64 {
        self.bin.len()
    }

    /// Appends frame `frame` (the caller checks sizes, order and limits).
    pub(crate) fn frame(&mut self, frame: u64, pos: &[[f64; 3]], poses: &[Pose]) -> io::Result<()> {
        let pos32: Vec<[f32; 3]> = pos.iter().map(|p| p.map(|x| x as f32)).collect();
        let nrm32: Vec<[f32; 3]> =
            tela::vertex_normals(&self.take.fabric, pos).iter().map(|n| n.map(|x| x as f32)).collect();
        let view = match self.vertex_view {
            Some(v) => v,
            None => {
                let v = self.root.push(buffer::View {
                    buffer: Index::new(0),
                    byte_length: USize64(0), // set by `finish`
                    byte_offset: Some(USize64(self.bin.len())),
                    byte_stride: Some(buffer::Stride(VEC3_BYTES as usize)),
                    name: Some("cloth vertices".into()),
                    target: Some(Valid(buffer::Target::ArrayBuffer)),
                    extensions: None,
                    extras: None,
                });
                self.vertex_view = Some(v);
                let p = self.vec3_accessor(v, &pos32, "cloth base positions", true)?;
                let n = self.vec3_accessor(v, &nrm32, "cloth base normals", false)?;
                let prim = &mut self.root.meshes[self.cloth_mesh.value()].primitives[0];
                prim.attributes.insert(Valid(mesh::Semantic::Positions), p);
                prim.attributes.insert(Valid(mesh::Semantic::Normals), n);
                self.base = Some((pos32.clone(), nrm32.clone()));
                v
            }
        };
        let (bp, bn) = self.base.as_ref().expect("set above");
        let dp: Vec<[f32; 3]> =
            pos.iter().zip(bp).map(|(p, b)| std::array::from_fn(|k| (p[k] - b[k] as f64) as f32)).collect();
        let dn: Vec<[f32; 3]> = nrm32.iter().zip(bn).map(|(n, b)| std::array::from_fn(|k| n[k] - b[k])).collect();
        let name = format!("frame {frame}");
        let positions = self.vec3_accessor(view, &dp, &format!("{name} position displacements"), true)?;
        let normals = self.vec3_accessor(view, &dn, &format!("{name} normal displacements"), false)?;
        let prim = &mut self.root.meshes[self.cloth_mesh.value()].primitives[0];
        prim.targets.get_or_insert_with(Vec::new).push(mesh::MorphTarget {
            positions: Some(positions),
            normals: Some(normals),
            tangents: None,
        });

        self.times.write_f32s([(frame as f64 * self.take.frame_s) as f32])?;
        for (t, p) in self.tracks.iter_mut().zip(poses) {
            t.moved |= t.first.is_some_and(|f| f != *p);
            t.first.get_or_insert(*p);
            t.translation.write_f32s(p.translation.map(|x| x as f32))?;
            t.rotation.write_f32s(unit_f32(p.rotation))?;
        }
        self.frames.push(frame);
        Ok(())
    }

    /// A VEC3 f32 accessor of `v`, appended to the cloth's vertex view.
    fn vec3_accessor(
        &mut self,
        view: Index<buffer::View>,
        v: &[[f32; 3]],
        name: &str,
        bounds: bool,
    ) -> io::Result<Index<json::Accessor>> {
        let start = self.root.buffer_views[view.value()].byte_offset.map_or(0, |o| o.0);
        let offset = self.bin.len() - start;
        self.bin.write_f32s(v.iter().flatten().copied())?;
        let (min, max) = if bounds { min_max(v) } else { (None, None) };
        Ok(self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(offset)),
            count: USize64(v.len() as u64),
            component_type: Valid(accessor::GenericComponentType(accessor::ComponentType::F32)),
            extensions: None,
            extras: None,
            type_: Valid(accessor::Type::Vec3),
            min,
            max,
            name: Some(name.into()),
            normalized: false,
            sparse: None,
        }))
    }

    /// Writes the GLB into `out`.
    pub(crate) fn finish(mut self, out: &mut impl Write) -> io::Result<()> {
        let n = self.frames.len() as u64;
        if n == 0 {
            return Err(io::Error::other("no frame was recorded"));
        }
        if let Some(v) = self.vertex_view {
            let view = &mut self.root.buffer_views[v.value()];
            view.byte_length = USize64(self.bin.len() - view.byte_offset.map_or(0, |o| o.0));
        }
        // Laid out after `bin`: the times, the weights' sparse indices and
        // values, then each moving collider's translations and rotations.
        let mut at = self.bin.len();
        let mut view = |root: &mut json::Root, bytes: u64, name: &str| {
            let v = root.push(plain_view(at, bytes, name));
            at += bytes;
            v
        };
        let times_view = view(&mut self.root, 4 * n, "times");
        let index_view = view(&mut self.root, 4 * n, "weights' sparse indices");
        let ones_view = view(&mut self.root, 4 * n, "weights' sparse values");
        let moving: Vec<usize> = (0..self.tracks.len()).filter(|&k| self.tracks[k].moved).collect();
        let pose_views: Vec<_> = moving
            .iter()
            .map(|&k| {
                let name = &self.take.colliders[k].prim;
                (
                    view(&mut self.root, 12 * n, &format!("{name} translations")),
                    view(&mut self.root, 16 * n, &format!("{name} rotations")),
                )
            })
            .collect();
        let bin_len = at;

        let f = self.take.frame_s;
        let (t0, t1) = (self.frames[0] as f64 * f, self.frames[n as usize - 1] as f64 * f);
        let times = self.root.push(json::Accessor {
            min: Some(value!([t0 as f32 as f64])),
            max: Some(value!([t1 as f32 as f64])),
            ..scalar(times_view, n, accessor::ComponentType::F32, "times in s")
        });
        let weights = self.root.push(json::Accessor {
            buffer_view: None,
            sparse: Some(accessor::sparse::Sparse {
                count: USize64(n),
                indices: accessor::sparse::Indices {
                    buffer_view: index_view,
                    byte_offset: USize64(0),
                    component_type: Valid(accessor::IndexComponentType(accessor::ComponentType::U32)),
                    extensions: None,
                    extras: None,
                },
                values: accessor::sparse::Values {
                    buffer_view: ones_view,
                    byte_offset: USize64(0),
                    extensions: None,
                    extras: None,
                },
                extensions: None,
                extras: None,
            }),
            ..scalar(index_view, n * n, accessor::ComponentType::F32, "weights: target k at key k")
        });
        let mut anim = json::Animation {
            extensions: None,
            extras: None,
            channels: Vec::new(),
            name: Some(self.take.scene.clone()),
            samplers: Vec::new(),
        };
        add_channel(
            &mut anim,
            self.cloth_node,
            animation::Property::MorphTargetWeights,
            times,
            weights,
            animation::Interpolation::Step,
        );
        for (&k, &(tv, rv)) in moving.iter().zip(&pose_views) {
            let node = self.tracks[k].node;
            let tr = self.root.push(json::Accessor {
                type_: Valid(accessor::Type::Vec3),
                ..scalar(tv, n, accessor::ComponentType::F32, "translations")
            });
            let rot = self.root.push(json::Accessor {
                type_: Valid(accessor::Type::Vec4),
                ..scalar(rv, n, accessor::ComponentType::F32, "rotations")
            });
            add_channel(&mut anim, node, animation::Property::Translation, times, tr, animation::Interpolation::Linear);
            add_channel(&mut anim, node, animation::Property::Rotation, times, rot, animation::Interpolation::Linear);
        }
        self.root.animations.push(anim);
        // Every collider's node starts where its collider stood at the first frame.
        for t in &self.tracks {
            let p = t.first.unwrap_or_default();
            let node = &mut self.root.nodes[t.node.value()];
            node.translation = Some(p.translation.map(|x| x as f32));
            node.rotation = Some(json::scene::UnitQuaternion(unit_f32(p.rotation)));
        }
        // Blender names shape keys after `targetNames`.
        let names: Vec<String> = self.frames.iter().map(|f| format!("frame {f}")).collect();
        let extras = serde_json::to_string(&value!({ "targetNames": names })).map_err(io::Error::other)?;
        self.root.meshes[self.cloth_mesh.value()].extras =
            Some(serde_json::value::RawValue::from_string(extras).map_err(io::Error::other)?);
        self.root.buffers.push(json::Buffer {
            byte_length: USize64(bin_len),
            name: None,
            uri: None,
            extensions: None,
            extras: None,
        });

        let mut text = self.root.to_vec().map_err(io::Error::other)?;
        text.resize(text.len().next_multiple_of(4), b' ');
        let bin_padded = bin_len.next_multiple_of(4);
        let total = 12 + 8 + text.len() as u64 + 8 + bin_padded;
        if total > MAX_GLB_BYTES {
            return Err(io::Error::other(format!(
                "the GLB would be {total} bytes, past the format's limit of {MAX_GLB_BYTES}"
            )));
        }
        out.write_all(b"glTF")?;
        out.write_all(&2u32.to_le_bytes())?;
        out.write_all(&(total as u32).to_le_bytes())?;
        out.write_all(&(text.len() as u32).to_le_bytes())?;
        out.write_all(b"JSON")?;
        out.write_all(&text)?;
        out.write_all(&(bin_padded as u32).to_le_bytes())?;
        out.write_all(b"BIN\0")?;
        self.bin.copy_into(out)?;
        self.times.copy_into(out)?;
        let row = |k: u64| (k * n + k) as u32;
        for k in 0..n {
            out.write_all(&row(k).to_le_bytes())?;
        }
        for _ in 0..n {
            out.write_all(&1f32.to_le_bytes())?;
        }
        let mut tracks: Vec<Option<Track>> = self.tracks.into_iter().map(Some).collect();
        for &k in &moving {
            let t = tracks[k].take().expect("each once");
            t.translation.copy_into(out)?;
            t.rotation.copy_into(out)?;
        }
        out.write_all(&vec![0u8; (bin_padded - bin_len) as usize])?;
        Ok(())
    }
}

fn material(name: &str, rgba: [f32; 4], roughness: f32) -> json::Material {
    json::Material {
        name: Some(name.into()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(rgba),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(roughness),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// A tightly packed view for non-vertex data (animation, sparse).
fn plain_view(offset: u64, bytes: u64, name: &str) -> buffer::View {
    buffer::View {
        buffer: Index::new(0),
        byte_length: USize64(bytes),
        byte_offset: Some(USize64(offset)),
        byte_stride: None,
        name: Some(name.into()),
        target: None,
        extensions: None,
        extras: None,
    }
}

/// A SCALAR accessor over a whole view (other fields overridable with `..`).
fn scalar(view: Index<buffer::View>, count: u64, c: accessor::ComponentType, name: &str) -> json::Accessor {
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count),
        component_type: Valid(accessor::GenericComponentType(c)),
        extensions: None,
        extras: None,
        type_: Valid(accessor::Type::Scalar),
        min: None,
        max: None,
        name: Some(name.into()),
        normalized: false,
        sparse: None,
    }
}

fn add_channel(
    anim: &mut json::Animation,
    node: Index<json::Node>,
    path: animation::Property,
    input: Index<json::Accessor>,
    output: Index<json::Accessor>,
    interpolation: animation::Interpolation,
) {
    let sampler = Index::push(
        &mut anim.samplers,
        animation::Sampler { extensions: None, extras: None, input, interpolation: Valid(interpolation), output },
    );
    anim.channels.push(animation::Channel {
        sampler,
        target: animation::Target { extensions: None, extras: None, node, path: Valid(path) },
        extensions: None,
        extras: None,
    });
}

/// Triangle indices in their own view.
fn push_indices(root: &mut json::Root, bin: &mut Spool, indices: &[u32]) -> io::Result<Index<json::Accessor>> {
    let view = root.push(buffer::View {
        target: Some(Valid(buffer::Target::ElementArrayBuffer)),
        ..plain_view(bin.len(), 4 * indices.len() as u64, "indices")
    });
    bin.write_u32s(indices.iter().copied())?;
    Ok(root.push(json::Accessor { ..scalar(view, indices.len() as u64, accessor::ComponentType::U32, "indices") }))
}

/// A static mesh primitive (positions, normals, indices), each in its own view.
fn push_trimesh(
    root: &mut json::Root,
    bin: &mut Spool,
    m: &TriMesh,
    material: Index<json::Material>,
) -> io::Result<mesh::Primitive> {
    let attr = |root: &mut json::Root, bin: &mut Spool, v: &[[f32; 3]], bounds: bool| -> io::Result<_> {
        let view = root.push(buffer::View {
            target: Some(Valid(buffer::Target::ArrayBuffer)),
            ..plain_view(bin.len(), VEC3_BYTES * v.len() as u64, "collider vertices")
        });
        bin.write_f32s(v.iter().flatten().copied())?;
        let (min, max) = if bounds { min_max(v) } else { (None, None) };
        Ok(root.push(json::Accessor {
            type_: Valid(accessor::Type::Vec3),
            min,
            max,
            ..scalar(view, v.len() as u64, accessor::ComponentType::F32, "collider vertices")
        }))
    };
    let positions = attr(root, bin, &m.positions, true)?;
    let normals = attr(root, bin, &m.normals, false)?;
    let indices = push_indices(root, bin, &m.indices)?;
    let attributes =
        BTreeMap::from([(Valid(mesh::Semantic::Positions), positions), (Valid(mesh::Semantic::Normals), normals)]);
    Ok(mesh::Primitive {
        attributes,
        extensions: None,
        extras: None,
        indices: Some(indices),
        material: Some(material),
        mode: Valid(mesh::Mode::Triangles),
        targets: None,
    })
}

/// An accessor's `min` and `max` (glTF requires them on positions), of the f32 values written.
fn min_max(v: &[[f32; 3]]) -> (Option<serde_json::Value>, Option<serde_json::Value>) {
    let (lo, hi) = v.iter().fold(([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]), |(lo, hi), p| {
        (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
    });
    let j = |a: [f32; 3]| value!(a.map(f64::from));
    (Some(j(lo)), Some(j(hi)))
}

/// A unit quaternion in f32, renormalised after rounding.
fn unit_f32(q: [f64; 4]) -> [f32; 4] {
    let l = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| (x / l) as f32)
}
