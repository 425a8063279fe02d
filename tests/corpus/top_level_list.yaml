# corpus: a list at the top
- open_window
- close_window
