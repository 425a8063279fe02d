# corpus: null at the top
~
