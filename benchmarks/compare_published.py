"""brdffit against the published fits of the MERL materials (Ngan 2005; Löw 2012 optional).

    python benchmarks/compare_published.py [--out DIR] [--tables ngan|low|all|T1,T2] [--materials N]
                                           [--design merl|spherical] [--sizes A,B,C]

The command line of :mod:`brdffit.datasets.comparison`, which says what is
compared (brdffit's fits of the NBRDF stand-ins against the fits their authors
made to the measured MERL data, which favours brdffit) and how.
"""

from brdffit.datasets.comparison import main

if __name__ == "__main__":
    raise SystemExit(main())
