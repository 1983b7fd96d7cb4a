// Scordelis-Lo roof (MacNeal & Harder 1985): cylindrical patch, radius R = 25, length
// 50, 40° either side of the crown, axis along X.  Half model x = 0..25 (midspan
// symmetry at x = 0, rigid diaphragm at x = 25), full angle -40°..40°, so the supports
// of the two planes never share a node.  Structured mesh (Layers): 32 divisions over the
// 80° arc, 16 along the half length (the quarter-model 16 x 16 of docs/shell.md);
// mesh.order 2 in the case splits every TRI6 into four TRI3, i.e. 32 x 32 per quarter.
// The arc is made by rotating a point about the X axis: no centre point (a geometric
// point that no element uses would become a free node of the model; the OpenCASCADE
// kernel makes none, the built-in kernel adds the arc centres).
SetFactory("OpenCASCADE");
R = 25; Lh = 25; phi = 40 * Pi / 180;
Point(1) = {0, -R * Sin(phi), R * Cos(phi)};
arc[] = Extrude {{1, 0, 0}, {0, 0, 0}, -2 * phi} { Point{1}; Layers{32}; };
roof[] = Extrude {Lh, 0, 0} { Curve{arc[1]}; Layers{16}; };
Physical Surface("roof") = {roof[1]};
Physical Curve("midspan") = {arc[1]};     // x = 0
Physical Curve("diaphragm") = {roof[0]};  // x = 25
Physical Point("free_edge_mid") = {1};    // (0, -R sin 40°, R cos 40°): the reference point
