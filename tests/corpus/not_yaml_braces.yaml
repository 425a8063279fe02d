# corpus: braces
{{{ : : [
