"""Seeing nets: pictures for notebooks (:mod:`petrikit.view.svg`) and the interactive
page of ``petrikit view`` (:mod:`petrikit.view.page`)."""
