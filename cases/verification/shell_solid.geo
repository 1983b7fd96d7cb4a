// Mixed model: a solid block 20 x 40 x 10 mm (x = 0..20) with a shell plate 100 x 40 mm
// in its mid-plane z = 5 (x = 20..120).  The plate's root edge lies on the block's end
// face but shares no nodes with it: the case joins both to a reference point.
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 20, 40, 10};
Rectangle(10) = {20, 0, 5, 100, 40};
e = 1e-3;
Physical Volume("block") = {1};
Physical Surface("root") = {1};        // x = 0
Physical Surface("block_end") = {2};   // x = 20
Physical Surface("plate") = {10};
Physical Curve("plate_root") = Curve In BoundingBox{20 - e, -e, 5 - e, 20 + e, 40 + e, 5 + e};
Physical Curve("plate_tip") = Curve In BoundingBox{120 - e, -e, 5 - e, 120 + e, 40 + e, 5 + e};
