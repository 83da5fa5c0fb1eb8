//! Integration tests of the marker-cube tracker (one test binary).

mod accuracy;
mod calibration;
mod charuco;
mod commission;
mod errors;
mod flip;
mod hard_frames;
mod replay;
mod tracking;
