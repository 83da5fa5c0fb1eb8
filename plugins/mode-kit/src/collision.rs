//! Robot self-collision (§4.4.3.1) and robot-vs-obstacle checks with parry.
//!
//! Each [`LinkGeometry`] of the robot becomes a parry shape on its link.
//! The (dof+1)×(dof+1) collision matrix (index 0 = base) says which link
//! pairs are checked: adjacent links (one joint apart) and a link with itself
//! never are, and a task may exclude more pairs. Obstacles are checked
//! against links 1…dof (the base stands on the table and is static).

use nalgebra::Isometry3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::{Pose3, Rot3, Vec3};
use parry3d_f64::query::{contact, distance, intersection_test};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, Shape, SharedShape, TriMesh};
use rpar_sdk::robot::{LinkGeometry, LinkShape};

use crate::convert;

/// A shape placed in some frame.
#[derive(Clone)]
pub struct Placed {
    /// Link index (0 = base) or obstacle index.
    pub owner: usize,
    /// Pose of the shape in its owner's frame (links) or in B (obstacles).
    pub offset: Pose3,
    /// The parry shape.
    pub shape: SharedShape,
}

impl std::fmt::Debug for Placed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Placed").field("owner", &self.owner).finish_non_exhaustive()
    }
}

/// A link shape whose mesh could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("link {link}: unusable collision shape: {reason}")]
pub struct ShapeError {
    /// Link index.
    pub link: usize,
    /// Why.
    pub reason: String,
}

/// The AABB of `shape` at `pose`. A cylinder's in closed form — the
/// Minkowski sum of its axis segment and its disc, half-extent
/// `h |a_k| + r √(1 − a_k²)` along world axis k for the unit axis a — where
/// parry's goes through six support-map queries (a tenth of a re-plan's
/// sampling). Widened by 1e-12 of its size so round-off never makes it
/// smaller than the exact box. Every other shape: parry's.
pub fn world_aabb(shape: &dyn Shape, pose: &Pose3) -> Aabb {
    let Some(c) = shape.as_cylinder() else { return shape.compute_aabb(pose) };
    let a = pose.rotation * Vec3::Y;
    let disc = |ak: f64| (1.0 - ak * ak).max(0.0).sqrt();
    let (h, r) = (c.half_height, c.radius);
    let pad = 1e-12 * (h + r);
    let half = Vec3::new(h * a.x.abs() + r * disc(a.x), h * a.y.abs() + r * disc(a.y), h * a.z.abs() + r * disc(a.z)) + Vec3::splat(pad);
    Aabb::new(pose.translation - half, pose.translation + half)
}

/// parry aligns cylinders and capsules with y; rpar's are along z.
fn z_to_y() -> Pose3 {
    Pose3::from_rotation(Rot3::from_rotation_x(std::f64::consts::FRAC_PI_2))
}

/// The parry shape of an rpar link shape and the extra local rotation it needs.
pub fn to_parry(link: usize, shape: &LinkShape) -> Result<(SharedShape, Pose3), ShapeError> {
    Ok(match shape {
        LinkShape::Cuboid { half_extents } => (SharedShape::new(Cuboid::new(convert::vec3(half_extents))), Pose3::identity()),
        LinkShape::Cylinder { radius, half_height } => (SharedShape::new(Cylinder::new(*half_height, *radius)), z_to_y()),
        LinkShape::Capsule { radius, half_height } => (SharedShape::new(Capsule::new_z(*half_height, *radius)), Pose3::identity()),
        LinkShape::Sphere { radius } => (SharedShape::new(Ball::new(*radius)), Pose3::identity()),
        LinkShape::Mesh { vertices, triangles } => {
            let v = vertices.iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
            let mesh = TriMesh::new(v, triangles.clone()).map_err(|e| ShapeError { link, reason: e.to_string() })?;
            (SharedShape::new(mesh), Pose3::identity())
        }
    })
}

/// A collision found at one configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hit {
    /// Links a < b collide.
    SelfCollision(usize, usize),
    /// Some link hits obstacle k.
    Obstacle(usize),
}

impl std::fmt::Display for Hit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&self.reason(), f)
    }
}

impl Hit {
    /// The issue reason of the hit.
    pub fn reason(&self) -> rpar_sdk::mode::IssueReason {
        match *self {
            Hit::SelfCollision(link_a, link_b) => rpar_sdk::mode::IssueReason::SelfCollision { link_a, link_b },
            Hit::Obstacle(index) => rpar_sdk::mode::IssueReason::Obstacle { index },
        }
    }
}

/// A collision at one configuration with the link and the depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// What collides.
    pub hit: Hit,
    /// The link (for a self-collision, the farther one from the base).
    pub link: usize,
    /// Penetration depth (m); 0 when parry has no depth for the shape pair.
    pub depth: f64,
}

/// The robot's collision model, the collision matrix and the static obstacles.
#[derive(Clone, Debug)]
pub struct Collider {
    dof: usize,
    links: Vec<Placed>,
    obstacles: Vec<(Placed, Aabb)>,
    /// Row-major (dof+1)² matrix: `check[a·(dof+1)+b]`.
    check: Vec<bool>,
    /// Shape pairs (indices into `links`) to test, from the matrix.
    pairs: Vec<(usize, usize)>,
    /// Links not checked against obstacles (a mode's own tool model stands for them).
    no_obstacle_check: Vec<usize>,
}

impl Collider {
    /// Builds the model from the robot's link geometry; obstacle shapes are
    /// posed in B; `excluded` lists extra link pairs not to check.
    pub fn new(
        dof: usize,
        geometry: &[LinkGeometry],
        obstacles: Vec<(SharedShape, Isometry3<f64>)>,
        excluded: &[(usize, usize)],
    ) -> Result<Self, ShapeError> {
        let mut links = Vec::with_capacity(geometry.len());
        for g in geometry {
            let (shape, local) = to_parry(g.link, &g.shape)?;
            links.push(Placed { owner: g.link.min(dof), offset: convert::pose(&g.offset) * local, shape });
        }
        let n = dof + 1;
        let mut check = vec![true; n * n];
        for a in 0..n {
            for b in 0..n {
                if a.abs_diff(b) <= 1 {
                    check[a * n + b] = false; // §4.4.3.1: adjacent links share a joint
                }
            }
        }
        for &(a, b) in excluded {
            if a < n && b < n {
                check[a * n + b] = false;
                check[b * n + a] = false;
            }
        }
        let mut pairs = Vec::new();
        for i in 0..links.len() {
            for j in i + 1..links.len() {
                let (a, b) = (links[i].owner, links[j].owner);
                if check[a * n + b] {
                    pairs.push((i, j));
                }
            }
        }
        let obstacles = obstacles
            .into_iter()
            .enumerate()
            .map(|(k, (shape, pose))| {
                let offset = convert::pose(&pose);
                let aabb = shape.compute_aabb(&offset);
                (Placed { owner: k, offset, shape }, aabb)
            })
            .collect();
        Ok(Self { dof, links, obstacles, check, pairs, no_obstacle_check: Vec::new() })
    }

    /// Stops checking `link` against the obstacles (self-collision checks of
    /// it stay): for a mode whose own swept tool model stands for the link
    /// that carries the tool (path following's tool capsule, §5.3.4).
    pub fn skip_obstacles_for(mut self, link: usize) -> Self {
        self.no_obstacle_check.push(link);
        self
    }

    /// The (dof+1)² collision matrix, row-major: true = the pair is checked.
    pub fn matrix(&self) -> &[bool] {
        &self.check
    }

    /// Number of obstacles.
    pub fn obstacle_count(&self) -> usize {
        self.obstacles.len()
    }

    /// Every collision at one configuration, given the link frames `T_B_Li`
    /// (index 0 = link 1). At most one hit per link pair and per obstacle.
    pub fn hits(&self, link_frames: &[Isometry3<f64>], out: &mut Vec<Hit>) {
        out.clear();
        let world = self.world(link_frames);
        for &(i, j) in &self.pairs {
            let hit = self.pair_hit(i, j);
            if !out.contains(&hit) && self.shapes_meet(&world, i, j) {
                out.push(hit);
            }
        }
        for (o, aabb) in &self.obstacles {
            for (i, l) in self.links.iter().enumerate() {
                if !self.meets_obstacles(l) || !world[i].1.intersects(aabb) {
                    continue;
                }
                if intersection_test(&world[i].0, &*l.shape, &o.offset, &*o.shape).map(|r| r.intersecting).unwrap_or(false) {
                    out.push(Hit::Obstacle(o.owner));
                    break;
                }
            }
        }
        let _ = self.dof;
    }
}

impl Collider {
    /// The self-collision of shape pair (i, j), links ordered.
    fn pair_hit(&self, i: usize, j: usize) -> Hit {
        let (a, b) = (self.links[i].owner, self.links[j].owner);
        Hit::SelfCollision(a.min(b), a.max(b))
    }

    /// Whether shapes i and j, posed in `world`, intersect (boxes first).
    fn shapes_meet(&self, world: &[(Pose3, Aabb)], i: usize, j: usize) -> bool {
        world[i].1.intersects(&world[j].1)
            && intersection_test(&world[i].0, &*self.links[i].shape, &world[j].0, &*self.links[j].shape).map(|r| r.intersecting).unwrap_or(false)
    }

    /// Whether `link`'s shape is checked against the obstacles (not the
    /// static base, not a link a mode's tool model stands for).
    fn meets_obstacles(&self, link: &Placed) -> bool {
        link.owner != 0 && !self.no_obstacle_check.contains(&link.owner)
    }

    fn world(&self, link_frames: &[Isometry3<f64>]) -> Vec<(Pose3, Aabb)> {
        let frame = |owner: usize| -> Pose3 {
            if owner == 0 { Pose3::identity() } else { convert::pose(&link_frames[(owner - 1).min(link_frames.len().saturating_sub(1))]) }
        };
        self.links
            .iter()
            .map(|l| {
                let p = frame(l.owner) * l.offset;
                (p, world_aabb(&*l.shape, &p))
            })
            .collect()
    }

    /// Every collision at one configuration (as [`hits`](Self::hits)) with
    /// its link and penetration depth, and the smallest distance of a
    /// checked link to an obstacle (`None` without obstacles; 0 when one
    /// touches). For checking executed motions, where depth and clearance
    /// are reported; slower than [`hits`](Self::hits).
    pub fn contacts(&self, link_frames: &[Isometry3<f64>], out: &mut Vec<Contact>) -> Option<f64> {
        out.clear();
        let world = self.world(link_frames);
        let depth = |p1: &Pose3, g1: &dyn Shape, p2: &Pose3, g2: &dyn Shape| -> f64 {
            match contact(p1, g1, p2, g2, 0.0) {
                Ok(Some(c)) => (-c.dist).max(0.0),
                _ => 0.0,
            }
        };
        for &(i, j) in &self.pairs {
            if !self.shapes_meet(&world, i, j) {
                continue;
            }
            let hit = self.pair_hit(i, j);
            let d = depth(&world[i].0, &*self.links[i].shape, &world[j].0, &*self.links[j].shape);
            match out.iter_mut().find(|c| c.hit == hit) {
                Some(c) => c.depth = c.depth.max(d),
                None => out.push(Contact { hit, link: self.links[i].owner.max(self.links[j].owner), depth: d }),
            }
        }
        let mut clearance: Option<f64> = None;
        for (o, _) in &self.obstacles {
            for (i, l) in self.links.iter().enumerate() {
                if !self.meets_obstacles(l) {
                    continue;
                }
                let gap = distance(&world[i].0, &*l.shape, &o.offset, &*o.shape).map(|d| d.distance).unwrap_or(f64::INFINITY);
                clearance = Some(clearance.map_or(gap, |c| c.min(gap)));
                if gap <= 0.0 {
                    let d = depth(&world[i].0, &*l.shape, &o.offset, &*o.shape);
                    let hit = Hit::Obstacle(o.owner);
                    match out.iter_mut().find(|c| c.hit == hit) {
                        Some(c) if c.depth >= d => {}
                        Some(c) => *c = Contact { hit, link: l.owner, depth: d },
                        None => out.push(Contact { hit, link: l.owner, depth: d }),
                    }
                }
            }
        }
        clearance.filter(|c| c.is_finite())
    }
}

/// A parry shape as `&dyn Shape` (for callers building obstacles).
pub fn as_shape(s: &SharedShape) -> &dyn Shape {
    &**s
}

#[cfg(test)]
mod tests {
    use super::*;
    use rpar_sdk::robot::LinkShape;

    fn ball(link: usize, r: f64) -> LinkGeometry {
        LinkGeometry { link, offset: Isometry3::identity(), shape: LinkShape::Sphere { radius: r } }
    }

    #[test]
    fn a_cylinders_closed_form_box_is_parrys_support_map_box() {
        // Random poses and sizes: the closed form holds parry's box and
        // exceeds it by no more than its 1e-12 padding plus round-off.
        let mut seed = 31u64;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let cyl = Cylinder::new(0.01 + rnd(), 0.01 + 0.3 * rnd());
            let axis = nalgebra::Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
            let iso = Isometry3::new(nalgebra::Vector3::new(rnd() - 0.5, rnd() - 0.5, rnd()) * 2.0, axis * 6.0);
            let pose = convert::pose(&iso);
            let (ours, parry) = (world_aabb(&cyl, &pose), cyl.compute_aabb(&pose));
            let tol = 1e-11 * (1.0 + cyl.half_height + cyl.radius);
            for k in 0..3 {
                assert!(ours.mins[k] <= parry.mins[k] + 1e-15 && ours.maxs[k] >= parry.maxs[k] - 1e-15, "{ours:?} ⊉ {parry:?}");
                assert!(parry.mins[k] - ours.mins[k] <= tol && ours.maxs[k] - parry.maxs[k] <= tol, "{ours:?} vs {parry:?}");
            }
        }
        // Not a cylinder: parry's own box.
        let ball = Ball::new(0.2);
        let pose = convert::pose(&Isometry3::translation(0.1, 0.2, 0.3));
        assert_eq!(world_aabb(&ball, &pose), ball.compute_aabb(&pose));
    }

    #[test]
    fn contacts_have_the_closed_form_depths_and_clearance() {
        // Three ball links; links 1 and 3 (not adjacent) overlap by 0.02 m,
        // link 2 reaches 0.01 m into a ball obstacle, link 3 stays 0.05 m clear of it.
        let geometry = [ball(1, 0.05), ball(2, 0.04), ball(3, 0.05)];
        let obstacle = (SharedShape::new(Ball::new(0.1)), Isometry3::translation(0.0, 1.0, 0.0));
        let col = Collider::new(3, &geometry, vec![obstacle], &[]).expect("balls");
        let frames = [Isometry3::translation(0.0, 0.0, 0.0), Isometry3::translation(0.0, 0.87, 0.0), Isometry3::translation(0.08, 0.0, 0.0)];
        let mut out = Vec::new();
        let clearance = col.contacts(&frames, &mut out).expect("an obstacle");
        let mut hits = Vec::new();
        col.hits(&frames, &mut hits);
        assert_eq!(out.iter().map(|c| c.hit).collect::<Vec<_>>(), hits, "the same hits as the fast check");
        let s = out.iter().find(|c| c.hit == Hit::SelfCollision(1, 3)).expect("1–3 overlap");
        assert_eq!(s.link, 3);
        assert!((s.depth - 0.02).abs() < 1e-9, "ball–ball depth r1 + r3 − d = 0.02, got {}", s.depth);
        let o = out.iter().find(|c| c.hit == Hit::Obstacle(0)).expect("link 2 in the obstacle");
        assert_eq!(o.link, 2);
        assert!((o.depth - 0.01).abs() < 1e-9, "0.04 + 0.1 − 0.13 = 0.01, got {}", o.depth);
        assert_eq!(clearance, 0.0, "a touching link makes the clearance 0");
        // Moved apart: no contact, and the clearance is the nearest gap (link 2: 0.2 − 0.14).
        let apart = [frames[0], Isometry3::translation(0.0, 0.7, 0.0), Isometry3::translation(0.3, 0.0, 0.0)];
        let clearance = col.contacts(&apart, &mut out).expect("an obstacle");
        assert!(out.is_empty(), "{out:?}");
        assert!((clearance - 0.16).abs() < 1e-9, "0.3 − 0.14 = 0.16, got {clearance}");
    }
}
