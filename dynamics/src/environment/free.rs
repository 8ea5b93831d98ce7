//! Free space: no environment.

use super::{Contact, Environment};
use nalgebra::{Isometry3, Vector6};

/// Free space: never in contact, zero wrench, storage and dissipation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FreeSpace;

impl Environment for FreeSpace {
    fn contact(&self, _pose: &Isometry3<f64>, _twist: &Vector6<f64>) -> Contact {
        Contact::NONE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_happens() {
        let c = FreeSpace.contact(&Isometry3::identity(), &Vector6::repeat(f64::NAN));
        assert_eq!(c, Contact::NONE);
    }
}
