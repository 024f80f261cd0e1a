# The paper's double-sided angled board (Esper et al., Appl. Sci. 2022, 12, 4134, section 2.6): two
# identical Calib.io boards (14 x 9 squares of 20 mm, 15.56 mm markers, DICT_5X5_250, ids 0..62)
# glued back to back, 1.2 mm apart. Cameras 0-3 see the front side, 4-5 the back. The rig frame is
# the front board's frame.
#
# Board frames are OpenCV 4.6's ChArUco frame: origin at the top-left outer corner of the squares,
# x right, y down, z into the board. The paper: "a 180 deg rotation around the y-axis and a
# translation of 280 mm and 1.2 mm in the x and z directions". In this frame the back board lies
# behind the front one, at z = +1.2 mm, with its x axis reversed and its y axis unchanged:
#   front_from_back = Translation(0.280, 0, 0.0012) * RotY(180 deg)
# (the same geometry is Translation(0.280, 0, -0.0012) * RotY(180 deg) in the frame of OpenCV
# before 4.6, whose z points out of the board). Quaternions are (x, y, z, w).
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
  - name: back
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
    first_marker_id: 0
    margin: 0.010
    rig_from_board: {translation: [0.280, 0, 0.0012], rotation_xyzw: [0, 1, 0, 0]}
views:
  0: front   # left/front
  1: front   # left/back
  2: front   # up/back
  3: front   # up/front
  4: back    # right/front
  5: back    # right/back
