// A jointed model whose modes `x` and `x_batch` would define `tau_x_batch` twice (the batched form
// of `tau_x`, and the kernel of `tau` in mode `x_batch`): one error naming both.
dtilde_macros::kernels! {
    frame A;
    frame 0 in A planar;
    frame L in 0 revolute j { origin o; axis a; }
    vector o = [0, 0, 0.1] fixed in 0;
    vector a = [0, 0, 1] fixed in L;
    scalar m = 2;
    vector c = [0.1, 0, 0] fixed in L;
    body L in L { mass m; at o + c; }
    mode x { zero w_j; }
    mode x_batch { zero w_j; }
}

fn main() {}
