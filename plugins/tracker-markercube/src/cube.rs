//! The marker-cube model (§3.2.1): ArUco markers on the faces of a cube on
//! the probe, in the cube frame T, and the probe tip.
//!
//! JSON, metres, in frame T:
//! `{"dictionary": "DICT_4X4_50", "markers": [{"id": 0, "corners": [[x,y,z] ×4]}, …], "tip": [x, y, z]}`.
//! Corners are in ArUco's detection order — top-left, top-right,
//! bottom-right, bottom-left, seen from outside the face — so detected corner
//! `k` pairs with model corner `k`.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use opencv::aruco;
use opencv::core::Ptr;
use serde::{Deserialize, Serialize};

use crate::error::{MarkerCubeError, Result};

/// OpenCV's predefined ArUco dictionaries, by name.
const DICTIONARIES: [(&str, aruco::PREDEFINED_DICTIONARY_NAME, i32); 16] = {
    use aruco::PREDEFINED_DICTIONARY_NAME as D;
    [
        ("DICT_4X4_50", D::DICT_4X4_50, 50),
        ("DICT_4X4_100", D::DICT_4X4_100, 100),
        ("DICT_4X4_250", D::DICT_4X4_250, 250),
        ("DICT_4X4_1000", D::DICT_4X4_1000, 1000),
        ("DICT_5X5_50", D::DICT_5X5_50, 50),
        ("DICT_5X5_100", D::DICT_5X5_100, 100),
        ("DICT_5X5_250", D::DICT_5X5_250, 250),
        ("DICT_5X5_1000", D::DICT_5X5_1000, 1000),
        ("DICT_6X6_50", D::DICT_6X6_50, 50),
        ("DICT_6X6_100", D::DICT_6X6_100, 100),
        ("DICT_6X6_250", D::DICT_6X6_250, 250),
        ("DICT_6X6_1000", D::DICT_6X6_1000, 1000),
        ("DICT_7X7_50", D::DICT_7X7_50, 50),
        ("DICT_7X7_100", D::DICT_7X7_100, 100),
        ("DICT_7X7_250", D::DICT_7X7_250, 250),
        ("DICT_7X7_1000", D::DICT_7X7_1000, 1000),
    ]
};

/// A validated name of a predefined ArUco dictionary.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DictionaryName {
    index: usize,
}

impl DictionaryName {
    /// Parses a name such as `DICT_4X4_50`.
    pub fn parse(name: &str) -> Result<Self> {
        DICTIONARIES
            .iter()
            .position(|(n, _, _)| *n == name)
            .map(|index| Self { index })
            .ok_or_else(|| MarkerCubeError::UnknownDictionary {
                name: name.to_owned(),
                known: DICTIONARIES.iter().map(|d| d.0).collect::<Vec<_>>().join(", "),
            })
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        DICTIONARIES[self.index].0
    }

    /// Number of marker ids in the dictionary.
    pub fn len(&self) -> i32 {
        DICTIONARIES[self.index].2
    }

    /// Always `false`: every predefined dictionary has markers.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of bits per marker side (4 for `DICT_4X4_*`).
    pub fn bits(&self) -> usize {
        4 + self.index / 4
    }

    /// OpenCV's dictionary object.
    pub fn opencv(&self) -> Result<Ptr<aruco::Dictionary>> {
        aruco::get_predefined_dictionary(DICTIONARIES[self.index].1)
            .map_err(MarkerCubeError::cv("aruco::getPredefinedDictionary"))
    }
}

/// One marker on the cube.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerModel {
    /// ArUco id.
    pub id: i32,
    /// Corners in T (m), ArUco order.
    pub corners: [Point3<f64>; 4],
    /// `T_T_M`: the marker's own frame (centre, x right, y up, z out of the face) in T.
    pub pose: Isometry3<f64>,
    /// Mean side length (m).
    pub side: f64,
}

impl MarkerModel {
    /// A marker of side `side` at pose `T_T_M` (z out of the face, y up as printed).
    pub fn from_pose(id: i32, pose: Isometry3<f64>, side: f64) -> Self {
        let corners = local_square(side).map(|p| pose.transform_point(&p));
        Self { id, corners, pose, side }
    }

    /// Outward face normal in T.
    pub fn normal(&self) -> Vector3<f64> {
        self.pose.rotation * Vector3::z()
    }
}

/// Corners of a square marker of side `s` in its own frame, ArUco order.
pub fn local_square(s: f64) -> [Point3<f64>; 4] {
    let h = 0.5 * s;
    [
        Point3::new(-h, h, 0.0),
        Point3::new(h, h, 0.0),
        Point3::new(h, -h, 0.0),
        Point3::new(-h, -h, 0.0),
    ]
}

/// The marker cube on the probe.
#[derive(Clone, Debug, PartialEq)]
pub struct CubeModel {
    /// The ArUco dictionary of the markers.
    pub dictionary: DictionaryName,
    /// The markers (ids unique).
    pub markers: Vec<MarkerModel>,
    /// The probe tip in T (m). The tip frame has T's orientation.
    pub tip: Vector3<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CubeFile {
    dictionary: String,
    markers: Vec<MarkerFile>,
    tip: [f64; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MarkerFile {
    id: i32,
    corners: [[f64; 3]; 4],
}

impl CubeModel {
    /// The default probe: markers of side `marker` (m) centred on the four side
    /// faces (+x, +y, −x, −y; ids `ids[0..4]`, printed upright with +z up) and,
    /// when a fifth id is given, on the top face (+z) of a cube of edge `edge`
    /// (m) centred at T's origin; the tip lies on −z at `tip_distance` (m).
    pub fn standard(dictionary: &str, ids: &[i32], marker: f64, edge: f64, tip_distance: f64) -> Result<Self> {
        let dictionary = DictionaryName::parse(dictionary)?;
        let h = 0.5 * edge;
        let faces: [(Vector3<f64>, Vector3<f64>); 5] = [
            (Vector3::x(), Vector3::z()),
            (Vector3::y(), Vector3::z()),
            (-Vector3::x(), Vector3::z()),
            (-Vector3::y(), Vector3::z()),
            (Vector3::z(), -Vector3::x()),
        ];
        let markers = ids
            .iter()
            .zip(faces)
            .map(|(&id, (n, up))| {
                let right = up.cross(&n);
                let rot = Rotation3::from_basis_unchecked(&[right, up, n]);
                let pose = Isometry3::from_parts(Translation3::from(n * h), UnitQuaternion::from_rotation_matrix(&rot));
                MarkerModel::from_pose(id, pose, marker)
            })
            .collect();
        let model = Self { dictionary, markers, tip: Vector3::new(0.0, 0.0, -tip_distance) };
        model.validate(Path::new("<standard>"))?;
        Ok(model)
    }

    /// The probe: `DICT_4X4_50`, ids 0–4, 50 mm markers on a 60 mm cube, tip 150 mm from the centre.
    pub fn default_probe() -> Self {
        match Self::standard("DICT_4X4_50", &[0, 1, 2, 3, 4], 0.050, 0.060, 0.150) {
            Ok(m) => m,
            // The arguments above are valid; this arm is unreachable in practice.
            Err(_) => Self { dictionary: DictionaryName { index: 0 }, markers: Vec::new(), tip: Vector3::zeros() },
        }
    }

    /// Reads and validates a cube model JSON file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates cube model JSON; `path` names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Self> {
        let file: CubeFile = serde_json::from_str(text).map_err(|e| MarkerCubeError::Json {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let dictionary = DictionaryName::parse(&file.dictionary)?;
        let err = |reason: String| MarkerCubeError::Cube { path: path.to_owned(), reason };
        let mut markers = Vec::with_capacity(file.markers.len());
        for (i, m) in file.markers.iter().enumerate() {
            let corners = m.corners.map(|c| Point3::new(c[0], c[1], c[2]));
            // Metres on a hand-held cube: bounded before any arithmetic (a
            // corner at 1e308 would make the side infinite).
            if corners.iter().any(|c| !c.coords.iter().all(|v| v.is_finite() && v.abs() <= 2.0)) {
                return Err(err(format!("markers[{i}] (id {}): corners must be finite and within ±2 m of the cube origin", m.id)));
            }
            let (pose, side) = square_pose(&corners).map_err(|r| err(format!("markers[{i}] (id {}): {r}", m.id)))?;
            markers.push(MarkerModel { id: m.id, corners, pose, side });
        }
        if !file.tip.iter().all(|v| v.is_finite()) {
            return Err(err("tip must be finite".into()));
        }
        let model = Self { dictionary, markers, tip: Vector3::from(file.tip) };
        model.validate(path)?;
        Ok(model)
    }

    /// Checks ids (unique, inside the dictionary) and that there is at least one marker.
    pub fn validate(&self, path: &Path) -> Result<()> {
        let err = |reason: String| MarkerCubeError::Cube { path: path.to_owned(), reason };
        if self.markers.is_empty() {
            return Err(err("no markers".into()));
        }
        for (i, m) in self.markers.iter().enumerate() {
            if m.id < 0 || m.id >= self.dictionary.len() {
                return Err(err(format!("markers[{i}]: id {} is outside {} (0..{})", m.id, self.dictionary.name(), self.dictionary.len())));
            }
            if self.markers[..i].iter().any(|o| o.id == m.id) {
                return Err(err(format!("markers[{i}]: id {} appears twice", m.id)));
            }
        }
        if !(self.tip.norm() < 2.0) {
            return Err(err(format!("tip is {:.3} m from the cube origin: must be in metres", self.tip.norm())));
        }
        Ok(())
    }

    /// The model marker with ArUco id `id`.
    pub fn marker(&self, id: i32) -> Option<&MarkerModel> {
        self.markers.iter().find(|m| m.id == id)
    }

    /// Index of the marker with id `id`.
    pub fn index_of(&self, id: i32) -> Option<usize> {
        self.markers.iter().position(|m| m.id == id)
    }

    /// The JSON text of this model.
    pub fn to_json(&self) -> String {
        let file = CubeFile {
            dictionary: self.dictionary.name().to_owned(),
            markers: self
                .markers
                .iter()
                .map(|m| MarkerFile { id: m.id, corners: m.corners.map(|c| [c.x, c.y, c.z]) })
                .collect(),
            tip: [self.tip.x, self.tip.y, self.tip.z],
        };
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Writes the model as JSON.
    pub fn save(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json()).map_err(|source| MarkerCubeError::Io { path: PathBuf::from(path), source })
    }

    /// `T_C_tip` from `T_C_T`.
    pub fn tip_pose(&self, t_c_t: &Isometry3<f64>) -> Isometry3<f64> {
        t_c_t * Translation3::from(self.tip)
    }
}

/// The marker frame (`T_T_M`) and side of four corners in ArUco order, or why they are not a square.
pub fn square_pose(c: &[Point3<f64>; 4]) -> std::result::Result<(Isometry3<f64>, f64), String> {
    let edges = [c[1] - c[0], c[2] - c[1], c[3] - c[2], c[0] - c[3]];
    let lens = edges.map(|e| e.norm());
    let side = lens.iter().sum::<f64>() / 4.0;
    if !(side > 1e-3) {
        return Err(format!("side {side:.5} m is too small (corners must be in metres)"));
    }
    if lens.iter().any(|l| (l - side).abs() > 0.05 * side) {
        return Err(format!("edge lengths {lens:.4?} differ by more than 5 %: not a square"));
    }
    let centre = Point3::from((c[0].coords + c[1].coords + c[2].coords + c[3].coords) / 4.0);
    let x = (c[1] - c[0]) + (c[2] - c[3]);
    let y = (c[0] - c[3]) + (c[1] - c[2]);
    let z = x.cross(&y);
    if !(z.norm() > 1e-9) {
        return Err("corners are collinear".into());
    }
    let z = z.normalize();
    let x = x.normalize();
    let y = z.cross(&x);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let pose = Isometry3::from_parts(Translation3::from(centre.coords), UnitQuaternion::from_rotation_matrix(&rot));
    let local = local_square(side);
    for (k, (l, w)) in local.iter().zip(c).enumerate() {
        let d = (pose.transform_point(l) - w).norm();
        if d > 0.05 * side {
            return Err(format!("corner {k} is {:.1} mm off a planar square in ArUco order (TL, TR, BR, BL seen from outside)", d * 1e3));
        }
    }
    Ok((pose, side))
}
