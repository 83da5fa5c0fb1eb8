//! The SDK's editable parameters ([`RobotParameters`]) of a D-H model: every
//! row of the table (Table 6-1/6-2: D-H, limits, mass, centre of mass,
//! inertia, motor, friction) as labelled fields, and back to a validated
//! [`DhRobotFile`].

use rpar_sdk::mode::{ParamValue, Parameter};
use rpar_sdk::{LinkParameters, RobotError, RobotParameters};

use crate::chain::JointKind;
use crate::dh::{DhJoint, DhRobotFile};

fn float(name: &str, label: &str, v: f64) -> Parameter {
    Parameter { name: name.into(), label: label.into(), value: ParamValue::Float(v) }
}

const INERTIA: [&str; 6] = ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"];

fn link_fields(j: &DhJoint) -> Vec<Parameter> {
    let (pos, vel, eff) = match j.kind {
        JointKind::Revolute => ("deg", "rad/s", "N·m"),
        JointKind::Prismatic => ("mm", "m/s", "N"),
    };
    let (l, d) = (&j.limits, &j.dynamics);
    let mut f = vec![
        float("theta_deg", "D-H θ (deg)", j.theta_deg),
        float("d_mm", "D-H d (mm)", j.d_mm),
        float("a_mm", "D-H a (mm)", j.a_mm),
        float("alpha_deg", "D-H α (deg)", j.alpha_deg),
        float("range_min", &format!("range min ({pos})"), l.range_deg_or_mm.0),
        float("range_max", &format!("range max ({pos})"), l.range_deg_or_mm.1),
        float("velocity_max", &format!("velocity max ({vel})"), l.velocity_max_si),
        float("effort_max", &format!("effort max ({eff})"), l.effort_max_si),
    ];
    if let Some(m) = l.effort_min_si {
        f.push(float("effort_min", &format!("effort min ({eff})"), m));
    }
    f.extend([
        float("mass_kg", "mass (kg)", d.mass_kg),
        float("com_x_mm", "COM x (mm)", d.com_mm[0]),
        float("com_y_mm", "COM y (mm)", d.com_mm[1]),
        float("com_z_mm", "COM z (mm)", d.com_mm[2]),
    ]);
    for (k, name) in INERTIA.iter().enumerate() {
        f.push(float(name, &format!("I{} (kg·m²)", &name[1..]), d.inertia_kgm2[k]));
    }
    f.extend([
        float("motor_inertia", "motor I_m (kg·m²)", d.motor_inertia_kgm2),
        float("gear_ratio", "gear ratio r", d.gear_ratio),
        float("viscous", &format!("viscous friction ({eff}·s/{})", if j.kind == JointKind::Revolute { "rad" } else { "m" }), d.viscous_si),
        float("coulomb", &format!("Coulomb friction ({eff})"), d.coulomb_si),
    ]);
    f
}

/// The parameters of a D-H description.
pub fn parameters(file: &DhRobotFile, path: Option<std::path::PathBuf>) -> RobotParameters {
    let links = file
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let kind = if j.kind == JointKind::Revolute { "revolute" } else { "prismatic" };
            LinkParameters { name: j.name.clone(), title: format!("{} {} ({kind})", i + 1, j.name), fields: link_fields(j) }
        })
        .collect();
    RobotParameters {
        name: file.name.clone(),
        file: path,
        model: vec![
            float("gravity_x", "gravity x (m/s²)", file.gravity_si[0]),
            float("gravity_y", "gravity y (m/s²)", file.gravity_si[1]),
            float("gravity_z", "gravity z (m/s²)", file.gravity_si[2]),
        ],
        links,
        resizable: true,
    }
}

fn value(fields: &[Parameter], link: Option<usize>, name: &str) -> Result<Option<f64>, RobotError> {
    let Some(p) = fields.iter().find(|p| p.name == name) else { return Ok(None) };
    let v = match p.value {
        ParamValue::Float(v) => v,
        ParamValue::Int(i) => i as f64,
        _ => return Err(RobotError::InvalidParameter { link, field: name.into(), reason: "expected a number".into() }),
    };
    if !v.is_finite() {
        return Err(RobotError::InvalidParameter { link, field: name.into(), reason: format!("{v} is not a finite number") });
    }
    Ok(Some(v))
}

fn check(link: usize, j: &DhJoint) -> Result<(), RobotError> {
    let bad = |field: &str, reason: String| Err(RobotError::InvalidParameter { link: Some(link), field: field.into(), reason });
    let (d, l) = (&j.dynamics, &j.limits);
    if d.mass_kg < 0.0 {
        return bad("mass_kg", format!("mass {} kg must be >= 0", d.mass_kg));
    }
    if !(d.gear_ratio > 0.0) {
        return bad("gear_ratio", format!("gear ratio {} must be > 0", d.gear_ratio));
    }
    if !(d.motor_inertia_kgm2 >= 0.0) {
        return bad("motor_inertia", format!("rotor inertia {} kg·m² must be >= 0", d.motor_inertia_kgm2));
    }
    if !(d.viscous_si >= 0.0 && d.coulomb_si >= 0.0) {
        return bad("viscous", "friction coefficients must be >= 0".into());
    }
    if l.range_deg_or_mm.0 >= l.range_deg_or_mm.1 {
        return bad("range_min", format!("range {} … {} is empty", l.range_deg_or_mm.0, l.range_deg_or_mm.1));
    }
    if !(l.velocity_max_si > 0.0 && l.effort_max_si > 0.0) {
        return bad("velocity_max", "velocity and effort bounds must be > 0".into());
    }
    Ok(())
}

/// `base` with the values of `p` (links beyond `base`'s copy its last link;
/// names from `p`), every link checked. The chain itself (inertia tensors,
/// limits) is checked when the robot is built from the result.
pub fn apply(base: &DhRobotFile, p: &RobotParameters) -> Result<DhRobotFile, RobotError> {
    if p.links.is_empty() {
        return Err(RobotError::InvalidParameter { link: None, field: "links".into(), reason: "a chain needs at least one link".into() });
    }
    if p.name.trim().is_empty() {
        return Err(RobotError::InvalidParameter { link: None, field: "name".into(), reason: "the model needs a name".into() });
    }
    let mut out = base.clone();
    out.name = p.name.clone();
    for (k, axis) in ["gravity_x", "gravity_y", "gravity_z"].iter().enumerate() {
        if let Some(v) = value(&p.model, None, axis)? {
            out.gravity_si[k] = v;
        }
    }
    let last = base.joints.last().cloned().ok_or_else(|| RobotError::InvalidParameter { link: None, field: "links".into(), reason: "the base model has no link".into() })?;
    out.joints = p
        .links
        .iter()
        .enumerate()
        .map(|(i, lp)| {
            let mut j = base.joints.get(i).cloned().unwrap_or_else(|| last.clone());
            j.name = lp.name.clone();
            let f = &lp.fields;
            let at = Some(i);
            let set = |target: &mut f64, name: &str| -> Result<(), RobotError> {
                if let Some(v) = value(f, at, name)? {
                    *target = v;
                }
                Ok(())
            };
            set(&mut j.theta_deg, "theta_deg")?;
            set(&mut j.d_mm, "d_mm")?;
            set(&mut j.a_mm, "a_mm")?;
            set(&mut j.alpha_deg, "alpha_deg")?;
            set(&mut j.limits.range_deg_or_mm.0, "range_min")?;
            set(&mut j.limits.range_deg_or_mm.1, "range_max")?;
            set(&mut j.limits.velocity_max_si, "velocity_max")?;
            set(&mut j.limits.effort_max_si, "effort_max")?;
            if let Some(v) = value(f, at, "effort_min")? {
                j.limits.effort_min_si = Some(v);
            }
            let d = &mut j.dynamics;
            set(&mut d.mass_kg, "mass_kg")?;
            for (k, name) in ["com_x_mm", "com_y_mm", "com_z_mm"].iter().enumerate() {
                set(&mut d.com_mm[k], name)?;
            }
            for (k, name) in INERTIA.iter().enumerate() {
                set(&mut d.inertia_kgm2[k], name)?;
            }
            set(&mut d.motor_inertia_kgm2, "motor_inertia")?;
            set(&mut d.gear_ratio, "gear_ratio")?;
            set(&mut d.viscous_si, "viscous")?;
            set(&mut d.coulomb_si, "coulomb")?;
            check(i, &j)?;
            Ok(j)
        })
        .collect::<Result<_, RobotError>>()?;
    // Suggested gains and the controller calibration follow the joint
    // count or are dropped.
    if out.controller.as_ref().is_some_and(|g| !g.fits(out.joints.len())) {
        out.controller = None;
    }
    if out.acl.as_ref().is_some_and(|a| a.axes.len() != out.joints.len()) {
        out.acl = None;
    }
    Ok(out)
}
