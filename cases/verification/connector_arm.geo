// A 100 mm beam arm along X whose first point `arm_start` (the origin) is one end of the
// connector under test (connector_arm.yaml); the load acts at `tip`.
SetFactory("OpenCASCADE");
Point(1) = {0, 0, 0};
Point(2) = {100, 0, 0};
Line(1) = {1, 2};
Physical Curve("arm") = {1};
Physical Point("arm_start") = {1};
Physical Point("tip") = {2};
