// Mixed model: a solid block 50 x 10 x 10 mm (x = 0..50) carrying a beam arm along its
// centroid line (y = z = 5) from x = 50 to x = 100.  The arm's first point `arm_root`
// sits at the centre of the block's end face but is a separate node: the case couples
// the face to it.
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 50, 10, 10};
Point(101) = {50, 5, 5};
Point(102) = {100, 5, 5};
Line(101) = {101, 102};
Physical Volume("block") = {1};
Physical Surface("root") = {1};       // x = 0
Physical Surface("block_end") = {2};  // x = 50
Physical Curve("arm") = {101};
Physical Point("arm_root") = {101};
Physical Point("tip") = {102};
