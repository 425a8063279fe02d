# corpus: nothing but this comment
