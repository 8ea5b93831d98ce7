//! The bundled allocator bound for joint-space dimensions.

use nalgebra::{DefaultAllocator, Dim, U6, allocator::Allocator};

/// Every allocator capability the algorithms need for joint-space dimension `D`: vectors
/// `D×1`, square matrices `D×D` and Jacobians `6×D`.
///
/// Use it as `where DefaultAllocator: JointAllocator<D>`; it holds for `Const<N>` and `Dyn`.
/// (Same idea as nalgebra's `SameShapeAllocator`: one name for a long list of bounds.)
pub trait JointAllocator<D: Dim>: Allocator<D> + Allocator<D, D> + Allocator<U6, D> {}

impl<D: Dim> JointAllocator<D> for DefaultAllocator where
    DefaultAllocator: Allocator<D> + Allocator<D, D> + Allocator<U6, D>
{
}
