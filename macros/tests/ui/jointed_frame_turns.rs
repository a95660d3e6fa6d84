// A frame that turns freely in a jointed model: the error points at the frame's name.
dtilde_macros::kernels! {
    frame A;
    frame 0 in A planar;
    frame L in 0 revolute j { axis a; }
    frame M in L turns w;
    vector a = [0, 0, 1] fixed in L;
}

fn main() {}
