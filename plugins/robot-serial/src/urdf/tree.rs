//! The URDF kinematic tree: links, the joint above each link, the planned
//! chain from the root to the tip, and the values of every joint that is
//! not planned (locked joints and the mimic joints that follow them).

use std::collections::{HashMap, HashSet};

use urdf_rs::{Joint, JointType, Link, Robot};

/// Continuous joints have no position limit. [`rpar_sdk::Limits`] holds
/// finite ranges only (sliders, sampling and JSON reports need them), so a
/// continuous joint gets two full turns either way: no planned motion is cut
/// short by a wrap-around at ±π.
pub const CONTINUOUS_RANGE: f64 = 2.0 * std::f64::consts::TAU;

/// A problem with the tree: `(element, message)` for [`crate::ModelError::Urdf`].
pub type TreeError = (String, String);

/// Whether the joint moves (revolute, continuous or prismatic).
pub fn is_movable(j: &Joint) -> bool {
    matches!(j.joint_type, JointType::Revolute | JointType::Continuous | JointType::Prismatic)
}

/// `(lower, upper)` of a movable joint, continuous ones at ±[`CONTINUOUS_RANGE`].
pub fn joint_range(j: &Joint) -> (f64, f64) {
    if j.joint_type == JointType::Continuous { (-CONTINUOUS_RANGE, CONTINUOUS_RANGE) } else { (j.limit.lower, j.limit.upper) }
}

/// The links and joints of a URDF, checked to form one tree.
pub struct Tree<'a> {
    /// Links by name.
    pub links: HashMap<&'a str, &'a Link>,
    /// Joints below each link, in file order.
    pub children: HashMap<&'a str, Vec<&'a Joint>>,
    /// The joint above each link (none for the root).
    pub parent: HashMap<&'a str, &'a Joint>,
    /// Joints by name.
    pub joints: HashMap<&'a str, &'a Joint>,
    /// The root link.
    pub root: &'a str,
    robot: &'a Robot,
}

impl<'a> Tree<'a> {
    /// Indexes `robot`; errors name duplicate or unknown links, a link with
    /// two parents, several roots, and links the root does not reach.
    pub fn new(robot: &'a Robot) -> Result<Self, TreeError> {
        let links: HashMap<&str, &Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        if links.len() != robot.links.len() {
            return Err(("robot".into(), "two links have the same name".into()));
        }
        let mut joints = HashMap::new();
        let mut children: HashMap<&str, Vec<&Joint>> = HashMap::new();
        let mut parent: HashMap<&str, &Joint> = HashMap::new();
        for j in &robot.joints {
            if joints.insert(j.name.as_str(), j).is_some() {
                return Err((format!("joint {:?}", j.name), "two joints have this name".into()));
            }
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err((format!("joint {:?}", j.name), format!("names unknown link {l:?}")));
                }
            }
            if let Some(prev) = parent.insert(j.child.link.as_str(), j) {
                return Err((format!("link {:?}", j.child.link), format!("is the child of both {:?} and {:?}", prev.name, j.name)));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).filter(|n| !parent.contains_key(n)).collect();
        let [root] = roots.as_slice() else {
            return Err(("robot".into(), format!("expected one root link, found {}: {roots:?}", roots.len())));
        };
        let tree = Self { links, children, parent, joints, root, robot };
        let reached = tree.below(root);
        if let Some(l) = robot.links.iter().find(|l| !reached.contains(l.name.as_str())) {
            return Err((format!("link {:?}", l.name), "is not connected to the root link (the joints form a cycle)".into()));
        }
        Ok(tree)
    }

    /// Every link in the subtree of `link`, itself included.
    fn below(&self, link: &'a str) -> HashSet<&'a str> {
        let mut seen = HashSet::new();
        let mut stack = vec![link];
        while let Some(l) = stack.pop() {
            if seen.insert(l) {
                stack.extend(self.children.get(l).into_iter().flatten().map(|j| j.child.link.as_str()));
            }
        }
        seen
    }

    /// Links without children, in file order.
    pub fn leaves(&self) -> Vec<&'a str> {
        self.robot.links.iter().map(|l| l.name.as_str()).filter(|l| self.children.get(l).is_none_or(Vec::is_empty)).collect()
    }

    /// Child links of movable joints with no movable joint below them: one
    /// per branch of the movable tree (a serial arm has one).
    pub fn movable_ends(&self) -> Vec<&'a str> {
        self.robot
            .joints
            .iter()
            .filter(|j| is_movable(j))
            .map(|j| j.child.link.as_str())
            .filter(|&l| self.below(l).iter().all(|b| self.children.get(b).into_iter().flatten().all(|j| !is_movable(j))))
            .collect()
    }

    /// The joints from the root down to `tip`, root first.
    pub fn path_to(&self, tip: &str) -> Result<Vec<&'a Joint>, TreeError> {
        let Some((&tip, _)) = self.links.get_key_value(tip) else {
            return Err(("tip".into(), format!("no link named {tip:?}; leaves: {}", self.leaves().join(", "))));
        };
        let mut path = Vec::new();
        let mut link = tip;
        while let Some(j) = self.parent.get(link) {
            path.push(*j);
            link = j.parent.link.as_str();
        }
        path.reverse();
        Ok(path)
    }

    /// The value every movable joint outside `planned` is held at: `locks`,
    /// else its mimic rule applied to its master's value, else 0 clamped
    /// into its range. Errors: an unknown, fixed or planned-mimic joint, a
    /// lock outside the range, a lock on a mimic joint, a mimic cycle.
    pub fn held_values(&self, planned: &HashSet<&str>, locks: &[(String, f64)]) -> Result<HashMap<&'a str, f64>, TreeError> {
        let mut explicit: HashMap<&str, f64> = HashMap::new();
        for (name, value) in locks {
            let loc = || format!("lock {name:?}");
            let Some(j) = self.joints.get(name.as_str()) else {
                return Err((loc(), "no joint of that name".into()));
            };
            if !is_movable(j) {
                return Err((loc(), format!("joint {name:?} is {:?}; only revolute, continuous and prismatic joints are locked", j.joint_type)));
            }
            if j.mimic.is_some() {
                return Err((loc(), format!("joint {name:?} mimics another joint; lock its master instead")));
            }
            let (lo, hi) = joint_range(j);
            if !(value.is_finite() && *value >= lo - 1e-9 && *value <= hi + 1e-9) {
                return Err((loc(), format!("value {value} is outside the joint's range [{lo}, {hi}]")));
            }
            explicit.insert(j.name.as_str(), *value);
        }
        let mut held = HashMap::new();
        for j in self.robot.joints.iter().filter(|j| is_movable(j)) {
            if planned.contains(j.name.as_str()) {
                if let Some(m) = &j.mimic {
                    return Err((
                        format!("joint {:?}", j.name),
                        format!("mimics {:?} but lies in the planned chain; choose another tip or lock it through its master", m.joint),
                    ));
                }
                continue;
            }
            let v = self.held_value(j, planned, &explicit, 0)?;
            held.insert(j.name.as_str(), v);
        }
        Ok(held)
    }

    fn held_value(&self, j: &Joint, planned: &HashSet<&str>, explicit: &HashMap<&str, f64>, depth: usize) -> Result<f64, TreeError> {
        let loc = || format!("joint {:?}", j.name);
        if depth > self.robot.joints.len() {
            return Err((loc(), "its <mimic> rules form a cycle".into()));
        }
        if let Some(v) = explicit.get(j.name.as_str()) {
            return Ok(*v);
        }
        let Some(m) = &j.mimic else {
            let (lo, hi) = joint_range(j);
            return Ok(0f64.clamp(lo.min(hi), hi.max(lo)));
        };
        let Some(master) = self.joints.get(m.joint.as_str()) else {
            return Err((loc(), format!("<mimic joint={:?}> names no joint", m.joint)));
        };
        if planned.contains(master.name.as_str()) {
            return Err((loc(), format!("mimics the planned joint {:?}: coupled planned joints are not supported; choose another tip", master.name)));
        }
        let (k, c) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        if !(k.is_finite() && c.is_finite()) {
            return Err((loc(), "<mimic multiplier offset> must be finite".into()));
        }
        Ok(k * self.held_value(master, planned, explicit, depth + 1)? + c)
    }
}
