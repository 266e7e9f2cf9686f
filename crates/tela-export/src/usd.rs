//! USD ASCII (.usda): the cloth as a `Mesh` with time-sampled `points`,
//! `normals` and `extent`; spheres, capsules and boxes as `Sphere`, `Capsule`
//! and `Cube` prims, a plane as a large square `Mesh` (USD's gprims have no
//! infinite plane), each with time-sampled `xformOp:translate` and
//! `xformOp:orient`. Time codes are frame numbers, at the simulation's frame
//! rate.
//!
//! A .usda file groups each attribute's samples in one block, so frames cannot
//! be appended as they come: every animated attribute streams into its own
//! spool (a temporary file), and `finish` writes the file around them, copying
//! each spool into its block. Memory does not grow with the frame count.

use std::fmt::Write as _;
use std::io::{self, Write};

use tela::{DQuat, DVec3, Pose, Shape};

use crate::spool::Spool;
use crate::take::{plane_corners, Take};

/// Spool buffer sizes in bytes: the cloth's attributes are large, a collider's tiny.
const BIG: usize = 1 << 16;
const SMALL: usize = 1 << 12;

/// Colours as displayColor: the cloth's, the colliders'.
const CLOTH_RGB: [f32; 3] = [0.80, 0.35, 0.25];
const COLLIDER_RGB: [f32; 3] = [0.60, 0.62, 0.66];

/// One collider's animated transform.
struct Track {
    translate: Spool,
    orient: Spool,
    first: Option<Pose>,
    moved: bool,
}

/// A .usda being recorded.
pub(crate) struct UsdWriter {
    take: Take,
    points: Spool,
    normals: Spool,
    extent: Spool,
    tracks: Vec<Track>,
    first: Option<u64>,
    last: Option<u64>,
}

impl UsdWriter {
    pub(crate) fn new(take: Take, dir: &std::path::Path) -> io::Result<UsdWriter> {
        let tracks = (0..take.colliders.len())
            .map(|_| {
                Ok(Track {
                    translate: Spool::new(dir, SMALL)?,
                    orient: Spool::new(dir, SMALL)?,
                    first: None,
                    moved: false,
                })
            })
            .collect::<io::Result<_>>()?;
        Ok(UsdWriter {
            points: Spool::new(dir, BIG)?,
            normals: Spool::new(dir, BIG)?,
            extent: Spool::new(dir, SMALL)?,
            tracks,
            take,
            first: None,
            last: None,
        })
    }

    /// Appends frame `frame`'s samples (the caller checks sizes and order).
    pub(crate) fn frame(&mut self, frame: u64, pos: &[[f64; 3]], poses: &[Pose]) -> io::Result<()> {
        self.first.get_or_insert(frame);
        self.last = Some(frame);
        let normals = tela::vertex_normals(&self.take.fabric, pos);
        write_vec3s(&mut self.points, frame, pos)?;
        write_vec3s(&mut self.normals, frame, &normals)?;
        let (lo, hi) = bounds(pos);
        writeln!(self.extent, "            {frame}: [{}, {}],", f3(lo), f3(hi))?;
        for (t, p) in self.tracks.iter_mut().zip(poses) {
            t.moved |= t.first.is_some_and(|f| f != *p);
            t.first.get_or_insert(*p);
            writeln!(t.translate, "                {frame}: {},", d3(p.translation))?;
            writeln!(t.orient, "                {frame}: {},", quat(p.rotation))?;
        }
        Ok(())
    }

    /// Writes the file into `out`; returns the frames' range.
    pub(crate) fn finish(self, out: &mut impl Write) -> io::Result<()> {
        let (Some(first), Some(last)) = (self.first, self.last) else {
            return Err(io::Error::other("no frame was recorded"));
        };
        let take = &self.take;
        let fps = take.fps();
        let doc = format!("tela: scene {}, frames {first} to {last}", take.scene);
        write!(
            out,
            "#usda 1.0\n(\n    defaultPrim = \"tela\"\n    doc = {}\n    endTimeCode = {last}\n    framesPerSecond = \
             {fps}\n    metersPerUnit = 1\n    startTimeCode = {first}\n    timeCodesPerSecond = {fps}\n    upAxis = \
             \"Y\"\n)\n\ndef Xform \"tela\"\n{{\n",
            string(&doc)
        )?;
        // The cloth.
        let mut head = String::from("    def Mesh \"cloth\"\n    {\n        uniform bool doubleSided = 1\n");
        head += "        float3[] extent.timeSamples = {\n";
        out.write_all(head.as_bytes())?;
        self.extent.copy_into(out)?;
        let mut mid = String::from("        }\n        int[] faceVertexCounts = [");
        push_list(&mut mid, take.triangles.iter().map(|_| "3".to_string()));
        mid += "]\n        int[] faceVertexIndices = [";
        push_list(&mut mid, take.triangles.iter().flatten().map(u32::to_string));
        mid += "]\n        normal3f[] normals (\n            interpolation = \"vertex\"\n        )\n";
        mid += "        normal3f[] normals.timeSamples = {\n";
        out.write_all(mid.as_bytes())?;
        self.normals.copy_into(out)?;
        out.write_all(b"        }\n        point3f[] points.timeSamples = {\n")?;
        self.points.copy_into(out)?;
        write!(
            out,
            "        }}\n        color3f[] primvars:displayColor = [{}] (\n            interpolation = \"constant\"\n        \
             )\n        uniform token subdivisionScheme = \"none\"\n    }}\n",
            f3(CLOTH_RGB.map(f64::from))
        )?;
        // The colliders.
        out.write_all(b"\n    def Xform \"colliders\"\n    {\n")?;
        for (c, t) in take.colliders.iter().zip(self.tracks) {
            let (kind, body, shape_ops) = shape_prim(c);
            write!(
                out,
                "        def {kind} \"{}\" (\n            doc = {}\n        )\n        {{\n{body}",
                c.prim,
                string(&format!("{} ({})", c.name, c.kind.name()))
            )?;
            write!(out, "            color3f[] primvars:displayColor = [{}] (\n                interpolation = \"constant\"\n            )\n", f3(COLLIDER_RGB.map(f64::from)))?;
            let first = t.first.unwrap_or_default();
            if t.moved {
                out.write_all(b"            double3 xformOp:translate.timeSamples = {\n")?;
                t.translate.copy_into(out)?;
                out.write_all(b"            }\n            quatd xformOp:orient.timeSamples = {\n")?;
                t.orient.copy_into(out)?;
                out.write_all(b"            }\n")?;
            } else {
                write!(
                    out,
                    "            double3 xformOp:translate = {}\n            quatd xformOp:orient = {}\n",
                    d3(first.translation),
                    quat(first.rotation)
                )?;
            }
            let mut order = vec!["\"xformOp:translate\"".to_string(), "\"xformOp:orient\"".to_string()];
            for (decl, name) in shape_ops {
                writeln!(out, "            {decl}")?;
                order.push(format!("\"{name}\""));
            }
            write!(out, "            uniform token[] xformOpOrder = [{}]\n        }}\n", order.join(", "))?;
        }
        out.write_all(b"    }\n}\n")?;
        Ok(())
    }
}

/// A collider's prim type, its shape attributes, and the static ops that place
/// the shape in the collider's frame (declaration, op name).
fn shape_prim(c: &crate::take::ColliderTake) -> (&'static str, String, Vec<(String, &'static str)>) {
    match c.shape {
        Shape::Sphere { radius: r } => (
            "Sphere",
            format!(
                "            float3[] extent = [{}, {}]\n            double radius = {r}\n",
                f3([-r; 3]),
                f3([r; 3])
            ),
            vec![],
        ),
        Shape::Capsule { a, b, radius: r } => {
            // USD's capsule lies along its local Z, about its origin; turn Z onto a -> b.
            let h = (b - a).length();
            let axis = (b - a).try_normalize().unwrap_or(DVec3::Z);
            let turn = DQuat::from_rotation_arc(DVec3::Z, axis);
            let z = h / 2.0 + r;
            (
                "Capsule",
                format!(
                    "            uniform token axis = \"Z\"\n            float3[] extent = [{}, {}]\n            double \
                     height = {h}\n            double radius = {r}\n",
                    f3([-r, -r, -z]),
                    f3([r, r, z])
                ),
                vec![
                    (format!("double3 xformOp:translate:shape = {}", d3(((a + b) / 2.0).to_array())), "xformOp:translate:shape"),
                    (format!("quatd xformOp:orient:shape = {}", quat(turn.to_array())), "xformOp:orient:shape"),
                ],
            )
        }
        // The box's edge rounding is not drawn: a Cube has none.
        Shape::Box { half, .. } => (
            "Cube",
            "            float3[] extent = [(-1, -1, -1), (1, 1, 1)]\n            double size = 2\n".to_string(),
            vec![(format!("double3 xformOp:scale = {}", d3(half.to_array())), "xformOp:scale")],
        ),
        Shape::Plane { normal } => {
            let (centre, side) = c.plane_square.unwrap_or((DVec3::ZERO, 1.0));
            let corners = plane_corners(normal, centre, side).map(|p| p.to_array());
            let (lo, hi) = bounds(&corners);
            let pts: Vec<String> = corners.iter().map(|p| f3(*p)).collect();
            let n = f3(normal.to_array());
            (
                "Mesh",
                format!(
                    "            uniform bool doubleSided = 1\n            float3[] extent = [{}, {}]\n            int[] \
                     faceVertexCounts = [4]\n            int[] faceVertexIndices = [0, 1, 2, 3]\n            normal3f[] \
                     normals = [{n}, {n}, {n}, {n}] (\n                interpolation = \"vertex\"\n            )\n            \
                     point3f[] points = [{}]\n            uniform token subdivisionScheme = \"none\"\n",
                    f3(lo),
                    f3(hi),
                    pts.join(", ")
                ),
                vec![],
            )
        }
    }
}

/// One time sample of a vec3 array: `frame: [(x, y, z), ...],` in f32.
fn write_vec3s(s: &mut Spool, frame: u64, v: &[[f64; 3]]) -> io::Result<()> {
    let mut line = String::with_capacity(v.len() * 36 + 32);
    let _ = write!(line, "            {frame}: [");
    for (k, p) in v.iter().enumerate() {
        if k > 0 {
            line.push_str(", ");
        }
        line.push_str(&f3(*p));
    }
    line.push_str("],\n");
    s.write(line.as_bytes())
}

/// Componentwise minimum and maximum.
fn bounds(v: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    v.iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(lo, hi), p| {
        (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
    })
}

/// A float3 tuple: each value rounded to f32 and printed so that it reads back exactly.
fn f3(p: [f64; 3]) -> String {
    format!("({}, {}, {})", p[0] as f32, p[1] as f32, p[2] as f32)
}

/// A double3 tuple, exact.
fn d3(p: [f64; 3]) -> String {
    format!("({}, {}, {})", p[0], p[1], p[2])
}

/// A quaternion `[x, y, z, w]` as USD writes it: real part first.
fn quat(q: [f64; 4]) -> String {
    format!("({}, {}, {}, {})", q[3], q[0], q[1], q[2])
}

fn push_list(s: &mut String, items: impl Iterator<Item = String>) {
    for (k, item) in items.enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str(&item);
    }
}

/// A USD string literal.
fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_read_back() {
        assert_eq!(quat([0.0, 0.0, 0.0, 1.0]), "(1, 0, 0, 0)");
        assert_eq!(string("a \"b\" \\ c"), "\"a \\\"b\\\" \\\\ c\"");
        // f32 printing is the shortest that parses back to the same f32.
        let x = 0.123456789_f64;
        let s = f3([x, -x, 1e-30]);
        let parts: Vec<f32> =
            s.trim_matches(|c| c == '(' || c == ')').split(", ").map(|t| t.parse().unwrap()).collect();
        assert_eq!(parts, vec![x as f32, -x as f32, 1e-30_f64 as f32]);
    }
}
