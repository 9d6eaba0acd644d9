//! Shared by the picture tests and the `picture_report` example: generated
//! pictures with a known true silhouette (shapes with thin features on
//! transparency, photos of drawings on paper) and the outline measurements.
#![allow(dead_code)] // each user takes what it needs
#![allow(clippy::unwrap_used)] // test support: a failed unwrap is a failed test

pub mod drawings;
pub mod fidelity;
