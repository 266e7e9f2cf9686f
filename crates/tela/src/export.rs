//! Mesh export: the cloth as a Wavefront OBJ with smooth vertex normals.

use std::io::Write;

use crate::fabric::Fabric;

/// Area-weighted vertex normals of the cloth's triangles.
pub fn vertex_normals(fabric: &Fabric, pos: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; pos.len()];
    for [a, b, c] in fabric.triangles() {
        let (pa, pb, pc) = (pos[a], pos[b], pos[c]);
        let u = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
        let v = [pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]];
        let f = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        for p in [a, b, c] {
            for d in 0..3 {
                n[p][d] += f[d];
            }
        }
    }
    for v in &mut n {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if l > 0.0 {
            *v = v.map(|x| x / l);
        }
    }
    n
}

/// Writes `pos` as an OBJ mesh (vertices, normals, triangles) to `out`.
pub fn write_obj(out: &mut impl Write, fabric: &Fabric, pos: &[[f64; 3]], comment: &str) -> std::io::Result<()> {
    writeln!(out, "# tela cloth: {comment}")?;
    writeln!(out, "o cloth")?;
    for p in pos {
        writeln!(out, "v {:.9} {:.9} {:.9}", p[0], p[1], p[2])?;
    }
    for n in vertex_normals(fabric, pos) {
        writeln!(out, "vn {:.6} {:.6} {:.6}", n[0], n[1], n[2])?;
    }
    for t in fabric.triangles() {
        let [a, b, c] = t.map(|i| i + 1);
        writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    Ok(())
}
