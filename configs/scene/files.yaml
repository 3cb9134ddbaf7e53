# Your own scene from mesh files (STL/OBJ/PLY), in the world frame; see plugins/scene/files.py.
# Example (paths relative to the working directory):
#   surfaces:
#     - {path: meshes/blade_0.stl, name: blade_0, root: largest}         # longest boundary loop
#     - {path: meshes/blade_1.obj, root: {near: [0.0, 0.1, 0.07]}}       # loop nearest a point [m]
#     - {path: meshes/blade_2.ply, root: {vertex_file: meshes/blade_2_root.txt}}  # vertex ids
#   obstacles:
#     - {path: meshes/propeller.stl, name: propeller}                    # watertight if possible
#     - meshes/rudder.stl                                                # name = file stem
#   no_go:
#     - {name: hull, type: halfspace, normal: [-1, 0, 0], offset: 0.4}   # forbidden where n·p > offset
#     - {name: dock, type: box, min: [-1, -1, 1], max: [1, 1, 2]}
plugin: files
surfaces: []          # at least one is needed to run (InputError otherwise)
obstacles: []
root: largest         # default root curve: largest | {near: [x, y, z]} | {vertex_file: path}
no_go: []
units_scale: 1.0      # file units → metres (0.001 for millimetres)
