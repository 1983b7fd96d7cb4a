// Solid link 100 x 10 x 10 mm along X; its end face x = L is kinematically coupled to a
// reference point at the face centre (link_rp.yaml).
SetFactory("OpenCASCADE");
L = 100; B = 10; H = 10;
Box(1) = {0, 0, 0, L, B, H};
Physical Volume("link") = {1};
Physical Surface("root") = {1};   // x = 0
Physical Surface("end") = {2};    // x = L
