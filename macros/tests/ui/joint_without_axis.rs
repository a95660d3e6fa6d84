// A revolute joint without an axis: the error points at the end of its clauses.
dtilde_macros::kernels! {
    frame A;
    frame 0 in A planar;
    frame L in 0 revolute j { origin o; }
    vector o = [0, 0, 0.1] fixed in 0;
}

fn main() {}
