# corpus: an unclosed [
steps: [open_window, grasp_vessel
