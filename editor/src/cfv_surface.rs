//! Large sphere sets (the CFV, eq. 4.1) drawn as one translucent surface:
//! the boundary of the union of the spheres, extracted with surface nets on
//! a grid. A pixel then blends a few layers instead of one per overlapping
//! sphere, and 10⁵ spheres cost one mesh, not 10⁵ entities.

use nalgebra::{Point3, Vector3};

/// Sphere items with more spheres than this are drawn as their union's
/// surface: a few dozen overlapping translucent spheres (a short sweep with
/// a large r0) already stack into an opaque blob that hides the path.
pub const SURFACE_MIN_SPHERES: usize = 8;

/// Most grid corners used; the cell grows to stay under it.
const MAX_CORNERS: usize = 4_000_000;

/// A triangle mesh in B (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    /// Vertex positions.
    pub positions: Vec<Point3<f64>>,
    /// Outward unit normals, one per vertex.
    pub normals: Vec<Vector3<f64>>,
    /// Triangles (indices into `positions`).
    pub triangles: Vec<[u32; 3]>,
}

/// The grid of the signed field f(p) = r − min_i |p − c_i| (> 0 inside).
struct Field {
    origin: Point3<f64>,
    cell: f64,
    n: [usize; 3],
    f: Vec<f64>,
}

impl Field {
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.n[1] + j) * self.n[0] + i
    }

    fn corner(&self, i: usize, j: usize, k: usize) -> Point3<f64> {
        self.origin + Vector3::new(i as f64, j as f64, k as f64) * self.cell
    }

    /// Splats every sphere onto the corners within r + cell of its centre;
    /// corners farther from every centre keep −cell (outside, and no edge
    /// of length `cell` can cross the surface there).
    fn of_spheres(centres: &[Point3<f64>], radius: f64, cell: f64) -> Option<Self> {
        let (mut lo, mut hi) = (Point3::from([f64::INFINITY; 3]), Point3::from([f64::NEG_INFINITY; 3]));
        for c in centres {
            lo = lo.inf(c);
            hi = hi.sup(c);
        }
        let margin = radius + 2.0 * cell;
        let origin = lo - Vector3::repeat(margin);
        let extent = (hi - lo) + Vector3::repeat(2.0 * margin);
        let n = [0, 1, 2].map(|a| (extent[a] / cell).ceil() as usize + 1);
        if n.iter().product::<usize>() > MAX_CORNERS {
            return None;
        }
        let mut field = Self { origin, cell, n, f: vec![-cell; n[0] * n[1] * n[2]] };
        let reach = radius + cell;
        for c in centres {
            let from = [0, 1, 2].map(|a| ((c[a] - reach - origin[a]) / cell).floor().max(0.0) as usize);
            let to = [0, 1, 2].map(|a| (((c[a] + reach - origin[a]) / cell).ceil() as usize).min(n[a] - 1));
            for k in from[2]..=to[2] {
                for j in from[1]..=to[1] {
                    for i in from[0]..=to[0] {
                        let v = radius - (field.corner(i, j, k) - c).norm();
                        let idx = field.index(i, j, k);
                        if v > field.f[idx] {
                            field.f[idx] = v;
                        }
                    }
                }
            }
        }
        Some(field)
    }
}

/// The surface of the union of spheres of `radius` at `centres`, on a grid
/// of about `cell` (enlarged for huge sets). `None` for no or bad input.
pub fn union_surface(centres: &[Point3<f64>], radius: f64, cell: f64) -> Option<SurfaceMesh> {
    if centres.is_empty() || !(radius > 0.0 && radius.is_finite() && cell > 0.0) || centres.iter().any(|c| !c.iter().all(|v| v.is_finite())) {
        return None;
    }
    let mut cell = cell;
    let field = loop {
        match Field::of_spheres(centres, radius, cell) {
            Some(f) => break f,
            None => cell *= 1.5,
        }
    };
    let [nx, ny, nz] = field.n;
    let inside = |i: usize, j: usize, k: usize| field.f[field.index(i, j, k)] > 0.0;
    // One vertex per cell the surface crosses: the mean of its edge crossings.
    let cells = (nx - 1) * (ny - 1) * (nz - 1);
    let cell_index = |i: usize, j: usize, k: usize| (k * (ny - 1) + j) * (nx - 1) + i;
    let mut vertex_of = vec![u32::MAX; cells];
    let mut mesh = SurfaceMesh::default();
    const CORNERS: [[usize; 3]; 8] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]];
    const EDGES: [(usize, usize); 12] = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let v = CORNERS.map(|[a, b, c]| field.f[field.index(i + a, j + b, k + c)]);
                let n_in = v.iter().filter(|x| **x > 0.0).count();
                if n_in == 0 || n_in == 8 {
                    continue;
                }
                let (mut sum, mut count) = (Vector3::zeros(), 0.0);
                for (a, b) in EDGES {
                    if (v[a] > 0.0) != (v[b] > 0.0) {
                        let t = v[a] / (v[a] - v[b]);
                        let pa = field.corner(i + CORNERS[a][0], j + CORNERS[a][1], k + CORNERS[a][2]);
                        let pb = field.corner(i + CORNERS[b][0], j + CORNERS[b][1], k + CORNERS[b][2]);
                        sum += pa.coords + (pb - pa) * t;
                        count += 1.0;
                    }
                }
                // Outward normal: −∇f over the cell.
                let g = Vector3::new(
                    (v[1] + v[3] + v[5] + v[7]) - (v[0] + v[2] + v[4] + v[6]),
                    (v[2] + v[3] + v[6] + v[7]) - (v[0] + v[1] + v[4] + v[5]),
                    (v[4] + v[5] + v[6] + v[7]) - (v[0] + v[1] + v[2] + v[3]),
                );
                vertex_of[cell_index(i, j, k)] = mesh.positions.len() as u32;
                mesh.positions.push(Point3::from(sum / count));
                mesh.normals.push((-g).try_normalize(1e-12).unwrap_or_else(Vector3::z));
            }
        }
    }
    // One quad per grid edge the surface crosses, joining the four cells around it.
    for axis in 0..3 {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = [i, j, k];
                    if p[axis] + 1 >= field.n[axis] || p[u] == 0 || p[w] == 0 || p[u] + 1 >= field.n[u] || p[w] + 1 >= field.n[w] {
                        continue;
                    }
                    let mut q = p;
                    q[axis] += 1;
                    let (a, b) = (inside(p[0], p[1], p[2]), inside(q[0], q[1], q[2]));
                    if a == b {
                        continue;
                    }
                    let cell_at = |du: usize, dw: usize| {
                        let mut c = p;
                        c[u] -= du;
                        c[w] -= dw;
                        vertex_of[cell_index(c[0], c[1], c[2])]
                    };
                    let quad = [cell_at(1, 1), cell_at(0, 1), cell_at(0, 0), cell_at(1, 0)];
                    if quad.contains(&u32::MAX) {
                        continue;
                    }
                    // Wind the quad so its face normal points outwards.
                    let [q0, q1, q2, q3] = if a { quad } else { [quad[0], quad[3], quad[2], quad[1]] };
                    mesh.triangles.push([q0, q1, q2]);
                    mesh.triangles.push([q0, q2, q3]);
                }
            }
        }
    }
    Some(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One sphere: every vertex within a fraction of a cell of the sphere,
    /// normals radial, the surface closed (every edge shared by two triangles).
    #[test]
    fn a_single_sphere_is_a_closed_surface_on_the_sphere() {
        let c = Point3::new(0.3, -0.1, 0.4);
        let (r, h) = (0.045, 0.01);
        let m = union_surface(&[c], r, h).expect("surface");
        assert!(m.triangles.len() > 100);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let d = (p - c).norm();
            assert!((d - r).abs() < 0.25 * h, "vertex {d} m from the centre");
            assert!(n.dot(&(p - c).normalize()) > 0.9, "normal not radial");
        }
        let mut edges = std::collections::HashMap::new();
        for t in &m.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
            // Faces wound outwards.
            let (a, b, cc) = (m.positions[t[0] as usize], m.positions[t[1] as usize], m.positions[t[2] as usize]);
            let face = (b - a).cross(&(cc - a));
            assert!(face.dot(&(a - c)) > 0.0, "face wound inwards");
        }
        assert!(edges.values().all(|&k| k == 2), "open surface");
    }

    /// Two overlapping spheres: no vertex inside the union (the shared
    /// interior is not drawn), every vertex near one of the spheres.
    #[test]
    fn overlapping_spheres_give_only_the_outer_boundary() {
        let (r, h) = (0.045, 0.01);
        let cs = [Point3::new(0.0, 0.0, 0.3), Point3::new(0.05, 0.0, 0.3)];
        let m = union_surface(&cs, r, h).expect("surface");
        for p in &m.positions {
            let d = cs.iter().map(|c| (p - c).norm()).fold(f64::INFINITY, f64::min);
            assert!((d - r).abs() < 0.3 * h, "vertex {d} from the nearest centre");
        }
    }

    #[test]
    fn bad_input_gives_no_surface() {
        assert!(union_surface(&[], 0.04, 0.01).is_none());
        assert!(union_surface(&[Point3::origin()], 0.0, 0.01).is_none());
        assert!(union_surface(&[Point3::new(f64::NAN, 0.0, 0.0)], 0.04, 0.01).is_none());
    }
}
