// The 100 x 10 x 10 mm bar of cantilever.geo idealised as a beam: its centroid line
// (y = z = 5) from the root (x = 0) to the tip (x = 100).
SetFactory("OpenCASCADE");
L = 100;
Point(1) = {0, 5, 5};
Point(2) = {L, 5, 5};
Line(1) = {1, 2};
Physical Curve("bar") = {1};
Physical Point("root") = {1};
Physical Point("tip") = {2};
