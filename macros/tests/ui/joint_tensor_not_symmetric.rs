// A tensor constant that is not symmetric: the error points at the first entry that differs from
// its mirror.
dtilde_macros::kernels! {
    frame A;
    frame 0 in A planar;
    frame L in 0 revolute j { axis a; }
    vector a = [0, 0, 1] fixed in L;
    scalar m = 1;
    tensor I = [[0.1, 0.02, 0], [0, 0.1, 0], [0, 0, 0.1]] fixed in L;
    body L in L { mass m; inertia I; }
}

fn main() {}
