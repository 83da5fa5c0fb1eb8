//! A robot's editable parameters as plain data, so a host edits any robot
//! model the same way (the editor's robot panel, thesis Fig. 6.1) without
//! knowing its description format: see [`RobotModel::parameters`],
//! [`RobotModel::with_parameters`] and [`RobotModel::save_description`].
//!
//! [`RobotModel::parameters`]: crate::RobotModel::parameters
//! [`RobotModel::with_parameters`]: crate::RobotModel::with_parameters
//! [`RobotModel::save_description`]: crate::RobotModel::save_description

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::mode::{ParamValue, Parameter};

/// The editable parameters of one link (joint and the body it moves).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkParameters {
    /// The joint's name.
    pub name: String,
    /// A heading for people, e.g. `2 shoulder (revolute)`.
    pub title: String,
    /// The fields, each labelled with its unit (`mass (kg)`).
    pub fields: Vec<Parameter>,
}

/// Every editable parameter of a robot model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotParameters {
    /// Model name.
    pub name: String,
    /// The description file the model was read from, if any.
    pub file: Option<PathBuf>,
    /// Whole-model fields (e.g. gravity).
    pub model: Vec<Parameter>,
    /// One entry per link, base first.
    pub links: Vec<LinkParameters>,
    /// Whether [`RobotModel::with_parameters`](crate::RobotModel::with_parameters)
    /// accepts a different number of links (a new link copies the last one's fields).
    pub resizable: bool,
}

impl RobotParameters {
    /// The field `name` of link `link`, mutably.
    pub fn link_field_mut(&mut self, link: usize, name: &str) -> Option<&mut ParamValue> {
        self.links.get_mut(link)?.fields.iter_mut().find(|f| f.name == name).map(|f| &mut f.value)
    }

    /// Appends a link copied from the last one, renamed `joint{n}`.
    /// Returns `false` when the model is not resizable or has no link.
    pub fn add_link(&mut self) -> bool {
        let Some(last) = self.links.last().cloned().filter(|_| self.resizable) else { return false };
        let n = self.links.len() + 1;
        let name = format!("joint{n}");
        self.links.push(LinkParameters { title: format!("{n} {name}"), name, fields: last.fields });
        true
    }

    /// Removes the last link; a chain keeps at least one.
    pub fn remove_last_link(&mut self) -> bool {
        if self.resizable && self.links.len() > 1 {
            self.links.pop();
            true
        } else {
            false
        }
    }
}
