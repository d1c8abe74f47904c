window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"]],
    displayMath: [["\\[", "\\]"]],
    processEscapes: true,
    processEnvironments: true,
  },
  options: {
    ignoreHtmlClass: ".*|",
    processHtmlClass: "arithmatex",
  },
};

// MathJax itself is vendored (javascripts/tex-svg.js, MathJax 3.2.2), so equations render offline.
// Before MathJax has started, its own startup typesets the page.
document$.subscribe(() => {
  const output = MathJax.startup && MathJax.startup.output;
  if (!output || !MathJax.typesetPromise) return;
  if (output.clearFontCache) output.clearFontCache(); // SVG output
  else if (output.clearCache) output.clearCache(); // CHTML output
  MathJax.typesetClear();
  MathJax.texReset();
  MathJax.typesetPromise();
});
