//! Helpers shared by the editor's integration tests.

use std::path::Path;

/// Width, height and RGB pixels of a PNG; `None` while the file is missing
/// or not yet written in full.
pub fn try_read_png(path: &Path) -> Option<(u32, u32, Vec<[u8; 3]>)> {
    let file = std::fs::File::open(path).ok()?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().ok()?;
    let mut buf = vec![0; reader.output_buffer_size()?];
    let info = reader.next_frame(&mut buf).ok()?;
    let channels = info.color_type.samples();
    let pixels = buf[..info.buffer_size()].chunks(channels).map(|p| [p[0], p[1], p[2]]).collect();
    Some((info.width, info.height, pixels))
}

/// [`try_read_png`] of a file that must be there.
#[allow(dead_code)] // not every test binary reads a finished file
pub fn read_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    try_read_png(path).unwrap_or_else(|| panic!("{}: no PNG", path.display()))
}
