// Square plate a x a in the XY plane, centre point embedded for the output.
SetFactory("OpenCASCADE");
a = 100;
Rectangle(1) = {0, 0, 0, a, a};
Point(10) = {a / 2, a / 2, 0};
Point{10} In Surface{1};
Physical Surface("plate") = {1};
Physical Curve("edges") = {1, 2, 3, 4};
Physical Point("centre") = {10};
