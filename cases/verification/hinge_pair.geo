// Two steel blocks 50 x 10 x 10 mm along X joined at x = 50 by a hinge about +Y.
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 50, 10, 10};
Box(2) = {50, 0, 0, 50, 10, 10};
Physical Volume("A") = {1};
Physical Volume("B") = {2};
Physical Surface("root") = {1};
Physical Surface("a_end") = {2};
Physical Surface("b_start") = {7};
Physical Surface("tip") = {8};
