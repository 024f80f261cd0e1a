# The paper's ChArUco cuboid (Esper et al., Appl. Sci. 2022, 12, 4134, section 2.5): three
# identical Calib.io boards (14 x 9 squares of 20 mm, 15.56 mm markers, DICT_5X5_250, ids 0..62,
# 300 x 200 mm plates) on the front, top and back faces of a box. The rig frame is the front
# board's frame.
#
# Board frames are OpenCV 4.6's ChArUco frame: origin at the top-left outer corner of the squares,
# x to the right along the 14 squares, y down along the 9, z into the board (into the box).
# The paper gives the face geometry in the frame of OpenCV before 4.6 (origin bottom-left, y up,
# z out of the board):
#   front_from_top  = Translation(0.280, 0.187, -0.190) * RotY(180 deg) * RotX(-90 deg)
#   front_from_back = Translation(0.280, 0.000, -0.200) * RotY(180 deg)
# Converted with legacy_from_board = Translation(0, 0.180, 0) * RotX(180 deg) on both sides, they
# read, in the frames used here (rotation [[-1,0,0],[0,0,1],[0,1,0]] for the top face):
#   front_from_top  = Translation(0.280, -0.007, 0.010) * RotY(180 deg) * RotX(-90 deg)
#   front_from_back = Translation(0.280, 0.000, 0.200) * RotY(180 deg)
# i.e. the top board lies 7 mm above the front board's top edge of squares, its squares starting
# 10 mm behind the front face; the back board is 200 mm behind the front face, facing the other
# way. Quaternions are (x, y, z, w).
boards:
  - name: front
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
    first_marker_id: 0
    margin: 0.010
    rig_from_board: {translation: [0, 0, 0], rotation_xyzw: [0, 0, 0, 1]}
  - name: top
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
    first_marker_id: 0
    margin: 0.010
    rig_from_board: {translation: [0.280, -0.007, 0.010],
                     rotation_xyzw: [0, 0.70710678118654752, 0.70710678118654752, 0]}
  - name: back
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
    first_marker_id: 0
    margin: 0.010
    rig_from_board: {translation: [0.280, 0, 0.200], rotation_xyzw: [0, 1, 0, 0]}
# Camera positions (the <cam> of <prefix>_<cam>_<take>.bag) and the face each sees.
views:
  0: front   # left/front
  1: front   # left/back
  2: top     # up/back
  3: top     # up/front
  4: back    # right/front
  5: back    # right/back
