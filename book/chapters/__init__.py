"""What each chapter says about the shipped results, computed in one place per chapter.

A chapter's text argues; it quotes numbers with ``{glue:text}`name``` and states what they
mean in plain sentences. Module ``chNN`` of this package is the one place where chapter NN's
numbers are computed from the runs (the shipped ones, or a student's own):

    from chapters import ch06
    numbers = ch06.numbers()     # every value the chapter glues, by name
    ch06.SENTENCES               # the chapter's sentences about results, each with its test

The chapter glues ``numbers()`` in one removed cell and never checks a sentence itself, so a
student who re-runs it with other runs sees their own numbers and no error.
``tests/test_chapter_sentences.py`` checks, in seconds, that every sentence in ``SENTENCES``
is in the chapter's text word for word and holds for the shipped runs, and names the sentence
that broke. These modules belong to the book, not to ``quadlab``: the library computes
(claims tables, statistics, figures); the words about one set of results live here.
"""
