//! Stereo image sources: live cameras (two devices or one side-by-side
//! stream), video files, image-pair folders and the synthetic renderer.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};

use crate::detect::to_grey;
use crate::error::{MarkerCubeError, Result};
use crate::synthetic::SyntheticSequence;

/// One stereo pair of 8-bit grey images.
#[derive(Debug)]
pub struct StereoFrame {
    /// Left image.
    pub left: Mat,
    /// Right image.
    pub right: Mat,
    /// Capture time (s) on the source's clock, when known.
    pub stamp: Option<f64>,
    /// Where the frame came from (file names, frame index).
    pub label: String,
}

/// A source of stereo pairs.
pub trait StereoSource: Send {
    /// The next pair, or `None` at the end of a finite source.
    fn next_pair(&mut self) -> Result<Option<StereoFrame>>;
    /// A name for messages.
    fn name(&self) -> String;
}

/// The image formats a camera frame is read from, by their first bytes.
/// Anything else is refused before OpenCV sees it: its format sniffing also
/// tries decoders (DICOM through GDCM) that abort the process on a corrupt
/// file instead of returning an error (found by `make fuzz`).
const IMAGE_MAGIC: [(&str, &[u8]); 7] = [
    ("PNG", b"\x89PNG\r\n\x1a\n"),
    ("JPEG", b"\xff\xd8\xff"),
    ("BMP", b"BM"),
    ("TIFF", b"II*\0"),
    ("TIFF", b"MM\0*"),
    ("PGM", b"P5"),
    ("PPM", b"P6"),
];

/// Reads an image file as 8-bit grey (PNG, JPEG, BMP, TIFF, PGM or PPM).
pub fn read_grey(path: &Path) -> Result<Mat> {
    use std::io::Read;
    let mut head = [0u8; 8];
    let mut file = std::fs::File::open(path).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
    let got = file.read(&mut head).map_err(|source| MarkerCubeError::Io { path: path.to_owned(), source })?;
    if !IMAGE_MAGIC.iter().any(|(_, magic)| head[..got].starts_with(magic)) {
        let mut names: Vec<&str> = IMAGE_MAGIC.iter().map(|(n, _)| *n).collect();
        names.dedup();
        return Err(MarkerCubeError::Image { path: path.to_owned(), reason: format!("not a readable image (not {})", names.join(", ")) });
    }
    let img = imgcodecs::imread(path.as_os_str(), imgcodecs::IMREAD_GRAYSCALE).map_err(MarkerCubeError::cv("imgcodecs::imread"))?;
    if img.empty() {
        return Err(MarkerCubeError::Image { path: path.to_owned(), reason: "not a readable image".into() });
    }
    to_grey(&img)
}

/// Writes an 8-bit image (format from the extension).
pub fn write_image(path: &Path, img: &Mat) -> Result<()> {
    let ok = imgcodecs::imwrite(path.as_os_str(), img, &opencv::core::Vector::new()).map_err(MarkerCubeError::cv("imgcodecs::imwrite"))?;
    if !ok {
        return Err(MarkerCubeError::Image { path: path.to_owned(), reason: "could not write the image".into() });
    }
    Ok(())
}

/// Image pairs from two folders, matched in sorted file-name order.
#[derive(Debug)]
pub struct ImagePairFolders {
    pairs: Vec<(PathBuf, PathBuf)>,
    next: usize,
}

fn images_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir).map_err(|source| MarkerCubeError::Io { path: dir.to_owned(), source })?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg" | "bmp" | "pgm" | "ppm" | "tif" | "tiff")
            })
        })
        .collect();
    files.sort();
    Ok(files)
}

impl ImagePairFolders {
    /// Lists both folders; they must hold the same number of images.
    pub fn open(left_dir: &Path, right_dir: &Path) -> Result<Self> {
        let l = images_in(left_dir)?;
        let r = images_in(right_dir)?;
        if l.len() != r.len() {
            return Err(MarkerCubeError::Source {
                source_name: format!("{} + {}", left_dir.display(), right_dir.display()),
                reason: format!("{} left images but {} right images", l.len(), r.len()),
            });
        }
        Ok(Self { pairs: l.into_iter().zip(r).collect(), next: 0 })
    }

    /// The file pairs.
    pub fn pairs(&self) -> &[(PathBuf, PathBuf)] {
        &self.pairs
    }
}

impl ImagePairFolders {
    /// One stereo pair of image files (a source of one frame).
    pub fn pair(left: &Path, right: &Path) -> Self {
        Self { pairs: vec![(left.to_owned(), right.to_owned())], next: 0 }
    }
}

impl StereoSource for ImagePairFolders {
    fn next_pair(&mut self) -> Result<Option<StereoFrame>> {
        let Some((l, r)) = self.pairs.get(self.next).cloned() else { return Ok(None) };
        self.next += 1;
        Ok(Some(StereoFrame {
            left: read_grey(&l)?,
            right: read_grey(&r)?,
            stamp: None,
            label: format!("{} | {}", l.display(), r.display()),
        }))
    }
    fn name(&self) -> String {
        "image-pair folders".into()
    }
}

/// How a [`Capture`] is laid out.
#[derive(Clone, Debug, PartialEq)]
pub enum CaptureSpec {
    /// Two camera devices (left, right).
    Devices(i32, i32),
    /// One device delivering side-by-side frames (left half, right half).
    SideBySideDevice(i32),
    /// Two video files.
    Files(PathBuf, PathBuf),
    /// One side-by-side video file.
    SideBySideFile(PathBuf),
}

/// Live cameras or video files through OpenCV's `VideoCapture`.
pub struct Capture {
    spec: CaptureSpec,
    caps: Vec<videoio::VideoCapture>,
    frame: u64,
}

impl std::fmt::Debug for Capture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Capture").field("spec", &self.spec).field("frame", &self.frame).finish()
    }
}

impl Capture {
    /// Opens the devices or files.
    pub fn open(spec: CaptureSpec) -> Result<Self> {
        let name = format!("{spec:?}");
        let fail = |reason: String| MarkerCubeError::Source { source_name: name.clone(), reason };
        let open_dev = |i: i32| videoio::VideoCapture::new(i, videoio::CAP_ANY).map_err(|e| fail(e.message));
        let open_file = |p: &Path| -> Result<videoio::VideoCapture> {
            std::fs::metadata(p).map_err(|source| MarkerCubeError::Io { path: p.to_owned(), source })?;
            videoio::VideoCapture::from_file(p.as_os_str(), videoio::CAP_ANY).map_err(|e| fail(e.message))
        };
        let caps = match &spec {
            CaptureSpec::Devices(a, b) => vec![open_dev(*a)?, open_dev(*b)?],
            CaptureSpec::SideBySideDevice(a) => vec![open_dev(*a)?],
            CaptureSpec::Files(a, b) => vec![open_file(a)?, open_file(b)?],
            CaptureSpec::SideBySideFile(a) => vec![open_file(a)?],
        };
        for c in &caps {
            if !c.is_opened().map_err(MarkerCubeError::cv("VideoCapture::isOpened"))? {
                return Err(fail("could not be opened".into()));
            }
        }
        Ok(Self { spec, caps, frame: 0 })
    }

    fn grab(cap: &mut videoio::VideoCapture) -> Result<Option<Mat>> {
        let mut m = Mat::default();
        let ok = cap.read(&mut m).map_err(MarkerCubeError::cv("VideoCapture::read"))?;
        if !ok || m.empty() {
            return Ok(None);
        }
        Ok(Some(to_grey(&m)?))
    }
}

impl StereoSource for Capture {
    fn next_pair(&mut self) -> Result<Option<StereoFrame>> {
        self.frame += 1;
        let label = format!("{:?} frame {}", self.spec, self.frame);
        if self.caps.len() == 2 {
            let (a, b) = self.caps.split_at_mut(1);
            let (Some(l), Some(r)) = (Self::grab(&mut a[0])?, Self::grab(&mut b[0])?) else { return Ok(None) };
            return Ok(Some(StereoFrame { left: l, right: r, stamp: None, label }));
        }
        let Some(cap) = self.caps.first_mut() else { return Ok(None) };
        let Some(sbs) = Self::grab(cap)? else { return Ok(None) };
        let (w, h) = (sbs.cols() / 2, sbs.rows());
        if w < 1 {
            return Err(MarkerCubeError::Source { source_name: label, reason: "side-by-side frame is empty".into() });
        }
        let l = Mat::roi(&sbs, Rect::new(0, 0, w, h)).and_then(|m| m.try_clone()).map_err(MarkerCubeError::cv("Mat::roi"))?;
        let r = Mat::roi(&sbs, Rect::new(w, 0, w, h)).and_then(|m| m.try_clone()).map_err(MarkerCubeError::cv("Mat::roi"))?;
        Ok(Some(StereoFrame { left: l, right: r, stamp: None, label }))
    }
    fn name(&self) -> String {
        format!("{:?}", self.spec)
    }
}

/// The synthetic renderer as a source (loops over its frames).
#[derive(Debug)]
pub struct SyntheticSource {
    /// The sequence.
    pub sequence: SyntheticSequence,
    next: usize,
    /// Loop forever (demo) or stop after the last frame (tests).
    pub looping: bool,
}

impl SyntheticSource {
    /// Wraps a sequence.
    pub fn new(sequence: SyntheticSequence, looping: bool) -> Self {
        Self { sequence, next: 0, looping }
    }
}

impl StereoSource for SyntheticSource {
    fn next_pair(&mut self) -> Result<Option<StereoFrame>> {
        let n = self.sequence.config.frames;
        if self.next >= n {
            if !self.looping || n == 0 {
                return Ok(None);
            }
            self.next = 0;
        }
        let i = self.next;
        self.next += 1;
        let f = self.sequence.frame(i)?;
        Ok(Some(StereoFrame { left: f.left, right: f.right, stamp: Some(f.stamp), label: format!("synthetic frame {i}") }))
    }
    fn name(&self) -> String {
        "synthetic".into()
    }
}
