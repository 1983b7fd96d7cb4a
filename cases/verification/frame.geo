// L-shaped space frame: member 1 along X (0 -> a), member 2 along Y (a,0 -> a,b), z = 0.
SetFactory("OpenCASCADE");
a = 400; b = 300;
Point(1) = {0, 0, 0};
Point(2) = {a, 0, 0};
Point(3) = {a, b, 0};
Line(1) = {1, 2};
Line(2) = {2, 3};
Physical Curve("frame") = {1, 2};
Physical Point("base") = {1};
Physical Point("tip") = {3};
