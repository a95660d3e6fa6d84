// An option of `file = ...` after `urdf = ...`: the error points at it and names the only option.
dtilde_macros::kernels!(
    urdf = "../../../../macros/tests/ui/urdf/two_links.urdf",
    naive
);

fn main() {}
