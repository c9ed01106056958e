"""The body: geometry, prescribed kinematics, the vertebrae vehicle (shape and motion; what the
deform phase reads).
"""
