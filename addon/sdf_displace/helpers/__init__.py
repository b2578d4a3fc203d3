"""Plain-Python helpers of the add-on: no bpy, no native module, testable with pytest."""
