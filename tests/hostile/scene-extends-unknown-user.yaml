why: the home of a user that does not exist escaped as a ValueError traceback
scene: |
  version: 1
  extends: "~no-such-user-here/base.yaml"
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "extends: cannot expand '~no-such-user-here'"
