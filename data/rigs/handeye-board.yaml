# One ChArUco board for hand-eye calibration (the paper's board: Calib.io, 14 x 9 squares of 20 mm,
# 15.56 mm markers, DICT_5X5_250, ids 0..62, on a 300 x 200 mm plate). The rig frame is the board
# frame (OpenCV 4.6's ChArUco frame: origin at the top-left outer corner of the squares, x right,
# y down, z into the board). Every camera position sees it, so there are no views.
boards:
  - name: board
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
    first_marker_id: 0
    margin: 0.010
