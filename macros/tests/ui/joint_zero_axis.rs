// A joint whose axis is the zero vector: the error points at the axis in the joint.
dtilde_macros::kernels! {
    frame A;
    frame 0 in A planar;
    frame L in 0 prismatic j { axis a; }
    vector a = [0, 0, 0] fixed in L;
}

fn main() {}
