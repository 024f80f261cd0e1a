// rgbdcal report: counts script errors so a reader (or a test) sees them on the page itself:
// <body data-errors="N">, and each message in #report-errors.
(function () {
  'use strict';
  var count = 0;
  function note(message) {
    count += 1;
    document.body.setAttribute('data-errors', String(count));
    var list = document.getElementById('report-errors');
    if (!list) {
      list = document.createElement('pre');
      list.id = 'report-errors';
      list.className = 'errors';
      document.body.insertBefore(list, document.body.firstChild);
    }
    list.textContent += 'script error: ' + message + '\n';
  }
  window.rgbdcalNoteError = note;
  window.addEventListener('error', function (event) {
    note((event.message || 'error') + (event.lineno ? ' (line ' + event.lineno + ')' : ''));
  });
  window.addEventListener('unhandledrejection', function (event) {
    note('unhandled rejection: ' + String(event.reason));
  });
  var consoleError = console.error;
  console.error = function () {
    note(Array.prototype.join.call(arguments, ' '));
    return consoleError.apply(console, arguments);
  };
  document.body.setAttribute('data-errors', '0');
})();
