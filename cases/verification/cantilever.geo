// Cantilever block 100 x 10 x 10 mm (x along the length), OpenCASCADE kernel.
// Physical groups name the sets the case file uses.
SetFactory("OpenCASCADE");
L = 100; B = 10; H = 10;
Box(1) = {0, 0, 0, L, B, H};
Physical Volume("beam") = {1};
Physical Surface("root") = {1};   // x = 0
Physical Surface("tip") = {2};    // x = L
Mesh.MeshSizeMax = 2.5;
