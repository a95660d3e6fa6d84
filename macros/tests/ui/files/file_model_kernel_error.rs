// A model file whose kernel cannot be emitted: the message gives the line and column of the
// equation's name in the file.
dtilde_macros::kernels!(file = "../../../../macros/tests/ui/files/models/inputs_one_rust_name.dtl");

fn main() {}
