//! The bundled allocator bound for joint-space dimensions.

use nalgebra::{DefaultAllocator, Dim, U6, allocator::Allocator};

/// Every allocator capability the algorithms need for joint-space dimension `D`: vectors
/// `D×1`, square matrices `D×D` and Jacobians `6×D`, whose `f64` buffers can be sent and
/// shared between threads.
///
/// Use it as `where DefaultAllocator: JointAllocator<D>`; it holds for `Const<N>` and `Dyn`.
/// (Same idea as nalgebra's `SameShapeAllocator`: one name for a long list of bounds.) The
/// buffer bounds are associated-type bounds of the supertraits, so they are implied wherever
/// the bound is: `OVector<f64, D>`, `OMatrix<f64, D, D>` and `OMatrix<f64, U6, D>` are
/// `Send + Sync` in generic code without a `where` clause of their own (a `where` clause on
/// this trait would not carry to its users).
pub trait JointAllocator<D: Dim>:
    Allocator<D, Buffer<f64>: Send + Sync>
    + Allocator<D, D, Buffer<f64>: Send + Sync>
    + Allocator<U6, D, Buffer<f64>: Send + Sync>
{
}

impl<D: Dim> JointAllocator<D> for DefaultAllocator where
    DefaultAllocator: Allocator<D, Buffer<f64>: Send + Sync>
        + Allocator<D, D, Buffer<f64>: Send + Sync>
        + Allocator<U6, D, Buffer<f64>: Send + Sync>
{
}

#[cfg(test)]
mod tests {
    use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OMatrix, OVector, U6};

    use super::JointAllocator;

    fn send_sync<T: Send + Sync>() {}

    /// Generic code with only the bundled bound may send and share the joint-space buffers:
    /// the buffer bounds are implied (this function would not compile otherwise).
    fn joint_buffers_are_thread_safe<D: Dim>()
    where
        DefaultAllocator: JointAllocator<D>,
    {
        send_sync::<OVector<f64, D>>();
        send_sync::<OMatrix<f64, D, D>>();
        send_sync::<OMatrix<f64, U6, D>>();
    }

    #[test]
    fn the_bound_holds_for_const_and_dyn_and_implies_thread_safe_buffers() {
        joint_buffers_are_thread_safe::<Const<7>>();
        joint_buffers_are_thread_safe::<Dyn>();
    }
}
