//! Sparse QP backends behind one small trait.
